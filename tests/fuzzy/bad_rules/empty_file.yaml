# expect: the file is empty; expected a YAML mapping
# at: 1:1
