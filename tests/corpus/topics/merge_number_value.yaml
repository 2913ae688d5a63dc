# expect: wrench
<<: {wrench: 3}
