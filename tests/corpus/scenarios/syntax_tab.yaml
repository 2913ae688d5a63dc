# expect: not valid YAML
name: x
arena:
	width: 1
