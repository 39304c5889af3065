# sweep suites: segsweep_test(<name> <files>)
