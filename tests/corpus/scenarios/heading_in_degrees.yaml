# expect: headings are in radians (-90° would be -1.5708)
name: degrees
arena: {width: 7.8, height: 5.7}
start: {robot: [1.3, 2.0, -90]}
goal: [6.6, 2.65]
