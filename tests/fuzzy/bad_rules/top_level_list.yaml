# expect: no 'format' key
# at: 3:1
- format: fuzzycloth/rules
- version: 1
