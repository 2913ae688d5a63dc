# expect: top level must be a mapping
- name
- arena
