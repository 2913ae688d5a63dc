# expect: the file is empty
# nothing here
