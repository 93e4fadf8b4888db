"""Reading and writing the files mplog consumes and produces."""
