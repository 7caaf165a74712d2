# daemon/: the spancald service and the spancal command-line client.
add_subdirectory(common)
add_subdirectory(spancald)
add_subdirectory(cli)
