# Libraries shared by the core and the plugins, one per purpose. Each
# libs/<name>/ is the static library mic_<name> (mic::<name>, in tree and
# installed): sources beside its CMakeLists.txt, headers under
# include/mic/<name>/ (installed beside the interfaces' include/mic/).
# Plugins link them in (PIC, hidden visibility), so each plugin stays one
# self-contained library. Dependencies run one way:
#   base <- text <- tokenizers, formats <- reverie;  base <- navigation;  base <- features;
#   all of these <- learned_inputs (with libtorch);  torch_device (libtorch only)
#
# mic_library(<name> [INTERNAL] DEPS <libs...>): the library in the current
# folder. INTERNAL: for the plugins of this tree only, not installed (a
# library that links libtorch, which installed mic does not export).
function(mic_library name)
  cmake_parse_arguments(L "INTERNAL" "" "DEPS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  add_library(mic_${name} STATIC ${sources})
  add_library(mic::${name} ALIAS mic_${name})
  target_include_directories(mic_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(mic_${name} PUBLIC ${L_DEPS})
  target_compile_options(mic_${name} PRIVATE ${MIC_WARNINGS})
  set_target_properties(mic_${name} PROPERTIES EXPORT_NAME ${name} POSITION_INDEPENDENT_CODE ON
                        CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  if(NOT L_INTERNAL)
    install(TARGETS mic_${name} EXPORT micTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
    install(DIRECTORY include/mic DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  endif()
endfunction()

add_subdirectory(base)
add_subdirectory(text)
add_subdirectory(tokenizers)
add_subdirectory(formats)
add_subdirectory(navigation)
add_subdirectory(features)
add_subdirectory(reverie)
if(MIC_WITH_TORCH)
  add_subdirectory(learned_inputs)
  add_subdirectory(torch_device)
endif()
if(MIC_WITH_PYTHON)
  add_subdirectory(python)
endif()
