# expect: a scenario must be a mapping of fields at the top level
# expect-line: 3
- kind: ibvs
- name: x
