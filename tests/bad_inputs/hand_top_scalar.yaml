# expect: <file> | must hold a mapping at top level
42
