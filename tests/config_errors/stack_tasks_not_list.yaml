description: tasks must be a list
tasks: {tool: {type: frame_pose}}
