# One libFuzzer target per parser (the fuzz preset). A new parser's target is one
# file, fuzz/<name>_fuzz.cpp, plus its name in this list; its seeds go in
# fuzz/corpus/<name>/, its dictionary (optional) in fuzz/<name>.dict.
set(KEYSTONE_FUZZ_TARGETS
  read_image
  pfm
  pnm
  cascade_xml
  calibration
  annotations
  camera_calibration
  pose_text
  kitti_text
)

# ctest runs every target briefly over its seeds: the smoke run of scripts/test.
# New inputs go to the build folder, never into the corpus in the repository.
set(KEYSTONE_FUZZ_SECONDS 15 CACHE STRING "How long ctest runs each fuzz target, seconds")
# No input of a few KB may make a parser take more than this in one allocation: a
# declared size its data cannot hold must be refused before allocating.
set(KEYSTONE_FUZZ_MALLOC_LIMIT_MB 256 CACHE STRING "Largest single allocation a fuzz input may cause, MB")

# Only the library and the fuzz targets are built by default.
set_target_properties(keystone PROPERTIES EXCLUDE_FROM_ALL ON)

foreach(name IN LISTS KEYSTONE_FUZZ_TARGETS)
  add_executable(${name}_fuzz ${name}_fuzz.cpp)
  target_include_directories(${name}_fuzz PRIVATE ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name}_fuzz PRIVATE keystone_lib)
  target_link_options(${name}_fuzz PRIVATE -fsanitize=fuzzer)
  set(scratch ${CMAKE_BINARY_DIR}/fuzz-corpus/${name})
  file(MAKE_DIRECTORY ${scratch} ${CMAKE_BINARY_DIR}/fuzz-artifacts)
  # A target may come with a dictionary of its format's keywords, fuzz/<name>.dict.
  set(dictionary)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${name}.dict)
    set(dictionary -dict=${CMAKE_CURRENT_SOURCE_DIR}/${name}.dict)
  endif()
  add_test(NAME Fuzz.${name}
    COMMAND ${name}_fuzz -max_total_time=${KEYSTONE_FUZZ_SECONDS} -timeout=10 -rss_limit_mb=2048
            -malloc_limit_mb=${KEYSTONE_FUZZ_MALLOC_LIMIT_MB} ${dictionary}
            -artifact_prefix=${CMAKE_BINARY_DIR}/fuzz-artifacts/${name}-
            ${scratch} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
endforeach()
