name: bad_list
scenarios: 3
