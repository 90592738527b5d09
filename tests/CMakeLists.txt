find_package(GTest REQUIRED)
include(GoogleTest)

# One GoogleTest executable per module (tests/unit/test_<module>.cpp) and per validation case
# (tests/validation/test_<case>.cpp). Labels let `ctest -L unit` run only the fast ones.
function(slurry_add_test_dir dir label)
  file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/test_*.cpp)
  foreach(src ${test_sources})
    get_filename_component(name ${src} NAME_WE)
    set(target ${label}_${name})
    add_executable(${target} ${src})
    target_link_libraries(${target} PRIVATE slurry_lib slurry_warnings GTest::gtest_main)
    target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_compile_definitions(${target} PRIVATE SLURRY_BINARY="$<TARGET_FILE:slurry>"
                               SLURRY_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    add_dependencies(${target} slurry)
    # Names "<target>.<Suite>.<Test>", so that `ctest -R <module>` selects a module's tests.
    gtest_discover_tests(${target} TEST_PREFIX "${target}." PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
  endforeach()
endfunction()

slurry_add_test_dir(unit unit)
slurry_add_test_dir(validation validation)
slurry_add_test_dir(regression regression)

# Distributed runs against the one-rank run (tests/mpi/mpi_consistency.cpp), only in an MPI
# build: 2 and 3 ranks, as root and with more ranks than cores where need be (CI).
if(SLURRY_HAVE_MPI)
  add_executable(mpi_consistency mpi/mpi_consistency.cpp)
  target_link_libraries(mpi_consistency PRIVATE slurry_lib slurry_warnings)
  set(SLURRY_MPIEXEC_FLAGS --oversubscribe --bind-to none --allow-run-as-root)
  # Containers often forbid the cross-process memory access of OpenMPI's shared-memory transport
  # (vader's single copy): copy through the shared buffers instead, which works everywhere.
  set(SLURRY_MPI_TEST_ENV OMPI_MCA_btl_vader_single_copy_mechanism=none)
  foreach(variant walls walls-whole walls-x walls-xb walls-z12 walls-z3 lees-edwards grid-halo bricks-xz)
    set(ranks 2 3)
    if(variant STREQUAL "grid-halo")
      set(ranks 2 3 4)
    elseif(variant STREQUAL "bricks-xz")
      set(ranks 4)
    endif()
    foreach(np ${ranks})
      add_test(NAME mpi.consistency.${variant}.np${np}
               COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${np} ${SLURRY_MPIEXEC_FLAGS} ${MPIEXEC_PREFLAGS}
                       $<TARGET_FILE:mpi_consistency> ${MPIEXEC_POSTFLAGS} ${variant})
      set_tests_properties(mpi.consistency.${variant}.np${np} PROPERTIES LABELS mpi TIMEOUT 300
                           ENVIRONMENT ${SLURRY_MPI_TEST_ENV})
    endforeach()
  endforeach()
  # A checkpoint written by 2 ranks continues on 1 and on 3 (tests/mpi/restart_across_ranks.sh).
  add_test(NAME mpi.restart.np2_to_np1_and_np3
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi/restart_across_ranks.sh $<TARGET_FILE:slurry> ${MPIEXEC_EXECUTABLE}
                   ${SLURRY_MPIEXEC_FLAGS})
  set_tests_properties(mpi.restart.np2_to_np1_and_np3 PROPERTIES LABELS mpi TIMEOUT 300
                       ENVIRONMENT ${SLURRY_MPI_TEST_ENV})
endif()
