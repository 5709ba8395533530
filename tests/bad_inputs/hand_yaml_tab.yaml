# expect: <file> | is not valid YAML
fingers:
	- contact: {}
