# find_package(trackride): the library as trackride::trackride (its public
# headers need Eigen; SUNDIALS' serial CVODE and ARKODE are linked by path).
include(CMakeFindDependencyMacro)
find_dependency(Eigen3 3.3 NO_MODULE)
find_dependency(Threads)
include("${CMAKE_CURRENT_LIST_DIR}/trackrideTargets.cmake")
