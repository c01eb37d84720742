# Every folder plugins/<kind>/<name>/ with a CMakeLists.txt is a plugin; the
# global property MIC_IN_TREE_PLUGINS lists their targets (mic_<kind>_<name>),
# so tests that need every plugin built name none by hand.
file(GLOB plugin_lists CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/*/CMakeLists.txt)
list(SORT plugin_lists)
#
# With MIC_WITH_TORCH off (scripts/setup.sh without --torch), a plugin whose
# mic_plugin() call says TORCH is not configured at all; the registry reads
# not-built.json in the plugin folder to tell a user who names one how to
# build it, rather than "no such plugin".
set(in_tree_targets)
set(not_built)
foreach(list_file ${plugin_lists})
  get_filename_component(dir ${list_file} DIRECTORY)
  get_filename_component(name ${dir} NAME)
  get_filename_component(kind_dir ${dir} DIRECTORY)
  get_filename_component(kind ${kind_dir} NAME)
  file(READ ${list_file} list_text)
  if(NOT MIC_WITH_TORCH AND list_text MATCHES "mic_plugin\\([^)]*TORCH")
    list(APPEND not_built "{\"kind\": \"${kind}\", \"name\": \"${name}\", \"why\": \"it links libtorch\"}")
    continue()
  endif()
  add_subdirectory(${dir})
  string(REPLACE "-" "_" target mic_${kind}_${name})
  if(TARGET ${target})
    list(APPEND in_tree_targets ${target})
  endif()
endforeach()
set_property(GLOBAL PROPERTY MIC_IN_TREE_PLUGINS ${in_tree_targets})
if(not_built)
  list(JOIN not_built ",\n  " entries)
  file(WRITE ${MIC_PLUGIN_OUTPUT_DIR}/not-built.json
       "{\"plugins\": [\n  ${entries}\n ],\n \"how\": \"scripts/setup.sh --torch (or cmake -DMIC_WITH_TORCH=ON) builds them\"}\n")
else()
  file(REMOVE ${MIC_PLUGIN_OUTPUT_DIR}/not-built.json)
endif()
