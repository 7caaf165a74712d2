# daemon/: the spancald service and the spancal command-line client.
add_subdirectory(cli)
add_subdirectory(spancald)
