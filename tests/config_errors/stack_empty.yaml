description: no tasks
tasks: []
