# expect: fingers | must be a non-empty list
fingers: []
