%YAML:1.0
 a: 1
b---
0