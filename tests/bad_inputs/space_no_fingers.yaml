# expect: fingers | is required
name: s
