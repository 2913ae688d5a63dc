# expect: not valid YAML
name: !!python/object/apply:os.system ['true']
