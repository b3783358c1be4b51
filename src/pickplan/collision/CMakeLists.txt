find_package(fcl 0.7 REQUIRED)
pickplan_module(collision
  SOURCES scene.cpp mbm.cpp checker.cpp fcl_checker.cpp sphere_model.cpp sphere_checker.cpp
          sphere_kernel_generic.cpp sphere_kernel_avx2.cpp sphere_kernel_avx512.cpp acm.cpp sphere_cache.cpp
  PUBLIC_DEPS pickplan::robot pickplan::geometry Eigen3::Eigen
  PRIVATE_DEPS yaml-cpp fcl)
# The kernels: optimised for vectorisation in any build; the AVX2 and AVX-512 copies are only
# called after a run-time CPU check (SphereChecker), so the library still runs on any x86-64.
set_source_files_properties(sphere_kernel_generic.cpp PROPERTIES COMPILE_OPTIONS "-O3;-fno-math-errno;-Wno-psabi")
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|i.86")
  set_source_files_properties(sphere_kernel_avx2.cpp PROPERTIES
    COMPILE_OPTIONS "-O3;-fno-math-errno;-mavx2;-mfma;-ffp-contract=fast")
  set_source_files_properties(sphere_kernel_avx512.cpp PROPERTIES
    COMPILE_OPTIONS "-O3;-fno-math-errno;-mavx2;-mfma;-mavx512f;-mavx512vl;-mavx512bw;-mavx512dq;-ffp-contract=fast")
endif()
