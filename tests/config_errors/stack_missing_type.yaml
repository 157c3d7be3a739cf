description: broken stack
tasks:
  - {name: tool, frame: ee}
