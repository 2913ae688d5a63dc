# expect: anchors and aliases are not allowed
a: &a ["x","x","x","x","x","x","x","x"]
b: [*a,*a,*a,*a,*a,*a,*a,*a]
