# expect: 'wrench' is given twice
wrench: /a
wrench: /b
