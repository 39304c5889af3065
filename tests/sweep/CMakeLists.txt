# sweep suites: segsweep_test(<name> <files>)
include(jobfile.cmake)
include(spec.cmake)
