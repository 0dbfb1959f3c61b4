"""The command line on top of everything: the parser (`main`) and the subcommands. The only room
that may import every other one; nothing imports it."""
