# expect: the file is empty
# expect-line: 0
