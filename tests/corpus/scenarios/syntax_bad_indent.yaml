# expect: not valid YAML
name: x
 arena:
  width: 1
   height: 2
