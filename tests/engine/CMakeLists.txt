# engine suites: segsweep_test(<name> <files>)
