# tofarm::targets — targets are added as the module's sources land.
