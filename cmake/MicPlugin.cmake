# mic_plugin(<source> [TORCH] [LIBS <lib>...])
#
# Builds the plugin in the current folder plugins/<kind>/<name>/ as the
# shared library mic_<kind>_<name>. TORCH links libtorch. LIBS names helper
# libraries as mic::text, mic::tokenizers, ... (the same names in tree and
# installed). Installed with mic, so that out-of-tree plugins use the same
# function (find_package(mic)).
#
# After every link, mic-manifest writes mic_<kind>_<name>.mic.json beside the
# library (its descriptor as data: mic reads it instead of loading the
# library until a plugin of it is created); a library mic would refuse fails
# the build there. Installing writes the installed library's own manifest.
function(mic_plugin source)
  cmake_parse_arguments(P "TORCH" "NAME" "LIBS;SOURCES" ${ARGN})
  get_filename_component(name ${CMAKE_CURRENT_SOURCE_DIR} NAME)
  get_filename_component(kind_dir ${CMAKE_CURRENT_SOURCE_DIR} DIRECTORY)
  get_filename_component(kind ${kind_dir} NAME)
  if(P_NAME)
    set(target ${P_NAME})
  else()
    set(target mic_${kind}_${name})
  endif()
  string(REPLACE "-" "_" target ${target})
  add_library(${target} MODULE ${source} ${P_SOURCES})
  if(TARGET mic::interfaces)
    target_link_libraries(${target} PRIVATE mic::interfaces)
  else()
    target_link_libraries(${target} PRIVATE mic_interfaces)
  endif()
  if(P_TORCH)
    target_link_libraries(${target} PRIVATE ${TORCH_LIBRARIES})
  endif()
  if(P_LIBS)
    target_link_libraries(${target} PRIVATE ${P_LIBS})
  endif()
  target_compile_options(${target} PRIVATE -Wall -Wextra)
  set_target_properties(${target} PROPERTIES PREFIX "" CXX_VISIBILITY_PRESET hidden
                        VISIBILITY_INLINES_HIDDEN ON)
  if(DEFINED MIC_PLUGIN_OUTPUT_DIR)
    set_target_properties(${target} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${MIC_PLUGIN_OUTPUT_DIR})
  endif()
  if(TARGET mic-manifest)  # in tree
    set(manifest_tool $<TARGET_FILE:mic-manifest>)
    add_dependencies(${target} mic-manifest)
  elseif(TARGET mic::manifest)  # find_package(mic)
    set(manifest_tool $<TARGET_FILE:mic::manifest>)
  else()
    message(FATAL_ERROR "mic_plugin(): no mic-manifest tool (call find_package(mic) first)")
  endif()
  add_custom_command(TARGET ${target} POST_BUILD COMMAND ${manifest_tool} $<TARGET_FILE:${target}>
                     COMMENT "Writing the manifest of ${target}" VERBATIM)
  set_property(TARGET ${target} APPEND PROPERTY ADDITIONAL_CLEAN_FILES
               $<TARGET_FILE_DIR:${target}>/${target}.mic.json)
  if(DEFINED MIC_PLUGIN_INSTALL_DIR)
    install(TARGETS ${target} LIBRARY DESTINATION ${MIC_PLUGIN_INSTALL_DIR})
    # Written for the installed file itself: installing may rewrite a
    # library (its RPATH), which would leave a copied manifest stale.
    if(IS_ABSOLUTE "${MIC_PLUGIN_INSTALL_DIR}")
      set(installed "\$ENV{DESTDIR}${MIC_PLUGIN_INSTALL_DIR}/$<TARGET_FILE_NAME:${target}>")
    else()
      set(installed "\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${MIC_PLUGIN_INSTALL_DIR}/$<TARGET_FILE_NAME:${target}>")
    endif()
    install(CODE "execute_process(COMMAND \"${manifest_tool}\" \"${installed}\" COMMAND_ERROR_IS_FATAL ANY)")
  endif()
endfunction()
