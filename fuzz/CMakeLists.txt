# libFuzzer targets, one per parser. Configure with CC=clang CXX=clang++ -DOSIMSKIN_BUILD_FUZZ=ON.
# Each target is fuzz/fuzz_<name>.cpp; its regression inputs live in fuzz/corpus/<name>/.
file(GLOB OSIMSKIN_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(src ${OSIMSKIN_FUZZ_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE osimskin)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
