# expect: fingers[0].contact | is required
fingers:
  - {}
