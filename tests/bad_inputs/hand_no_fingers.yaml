# expect: fingers | is required
name: x
