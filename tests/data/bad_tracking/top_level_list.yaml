# expect: a scenario must be a mapping of fields at the top level
# expect-line: 3
- source
- camera
