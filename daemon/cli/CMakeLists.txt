# spancal command-line tool (offline simulate/solve now; daemon client later).
