# expect: top level must be a mapping
just words
