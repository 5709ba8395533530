# expect: fingers[0] | must be a mapping
fingers: [3]
