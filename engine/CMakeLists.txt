add_library(segsweep_engine
  Collision.cpp
  CorePinning.cpp
  ContactData.cpp
  DomainPartition.cpp
  HealthCheck.cpp
  Lanes.cpp
  NeighborList.cpp
  Observables.cpp
  Particles.cpp
  Settling.cpp
  Simulation.cpp
  ThreadDomain.cpp
  Stability.cpp)
target_include_directories(segsweep_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(segsweep_engine PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX)
