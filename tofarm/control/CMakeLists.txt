# tofarm::control — targets are added as the module's sources land.
