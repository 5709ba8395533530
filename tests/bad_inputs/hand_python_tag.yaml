# expect: <file> | is not valid YAML
fingers: !!python/object:os.system {}
