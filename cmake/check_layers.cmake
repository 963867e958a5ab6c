# The layers of the house, checked on every build: an #include "..." from a
# file of one layer may name a header of the same layer or of one below it,
# never of one above (DESIGN.md, "Layers"). A forbidden include fails the
# build, naming the file, the line and both layers.
#
#   cmake -DROOT=<source dir> -P cmake/check_layers.cmake
#
# A file of src/<folder>/ is of its folder's layer; a header of
# include/kinesphere/ is of the layer that implements it (the table below).
# Includes of other kinds (<system>, "libqhullcpp/...", "CLI/...", tests'
# own headers) are not layered. A folder or public header missing from the
# table is an error too, so that a new one is given its place.

cmake_minimum_required(VERSION 3.18)

if(NOT ROOT)
  message(FATAL_ERROR "check_layers: give -DROOT=<the source folder>")
endif()

# Lowest first. Each entry: the layer, then its public headers.
set(KINESPHERE_LAYERS
  "util:status.h,version.h,motion.h"
  "formats:read.h,units.h"
  "geometry:volume.h"
  "keyframes:keyframes.h,selection.h,movement.h,glitches.h"
  "pose:descriptor.h,pose_track.h"
  "metadata:metadata.h"
  "store:catalog.h"
  "take:take.h"
  "compare:compare.h"
  "search:pose_index.h,pose_search.h,pose_index_cache.h,phrase_search.h"
  "ingest:ingest.h"
  "synth:"
  "render:summary_svg.h,compare_svg.h"
  "query:query.h"
  "serve:serve.h")

set(rank 0)
set(layer_names "")
foreach(entry IN LISTS KINESPHERE_LAYERS)
  string(REPLACE ":" ";" parts "${entry}")
  list(GET parts 0 layer)
  list(LENGTH parts n)
  set(RANK_${layer} ${rank})
  list(APPEND layer_names ${layer})
  if(n GREATER 1)
    list(GET parts 1 headers)
    string(REPLACE "," ";" headers "${headers}")
    foreach(h IN LISTS headers)
      set(HEADER_${h} ${layer})
    endforeach()
  endif()
  math(EXPR rank "${rank} + 1")
endforeach()

# The layer of the header an include names; "" when it is not layered.
function(layer_of_include inc out)
  set(result "")
  if(inc MATCHES "^kinesphere/([^/]+)$")
    set(h ${CMAKE_MATCH_1})
    if(DEFINED HEADER_${h})
      set(result ${HEADER_${h}})
    else()
      set(result "?public:${h}")
    endif()
  elseif(inc MATCHES "^([a-z_]+)/[^/]+$")
    set(folder ${CMAKE_MATCH_1})
    if(DEFINED RANK_${folder})
      set(result ${folder})
    endif()
  endif()
  set(${out} "${result}" PARENT_SCOPE)
endfunction()

set(errors "")
file(GLOB_RECURSE sources "${ROOT}/src/*.cc" "${ROOT}/src/*.h")
file(GLOB headers "${ROOT}/include/kinesphere/*.h")
foreach(file IN LISTS sources headers)
  file(RELATIVE_PATH rel "${ROOT}" "${file}")
  if(rel MATCHES "^src/([^/]+)/")
    set(from ${CMAKE_MATCH_1})
    if(NOT DEFINED RANK_${from})
      list(APPEND errors "${rel}: src/${from}/ has no layer (add it to cmake/check_layers.cmake)")
      continue()
    endif()
  else()
    get_filename_component(h "${file}" NAME)
    if(NOT DEFINED HEADER_${h})
      list(APPEND errors "${rel}: a public header with no layer (add it to cmake/check_layers.cmake)")
      continue()
    endif()
    set(from ${HEADER_${h}})
  endif()
  file(STRINGS "${file}" lines REGEX "^[ \t]*#[ \t]*include[ \t]*\"")
  foreach(line IN LISTS lines)
    if(NOT line MATCHES "include[ \t]*\"([^\"]+)\"")
      continue()
    endif()
    set(inc ${CMAKE_MATCH_1})
    layer_of_include("${inc}" to)
    if(to STREQUAL "")
      continue()
    endif()
    if(to MATCHES "^\\?public:")
      list(APPEND errors "${rel}: includes ${inc}, a public header with no layer")
      continue()
    endif()
    if(RANK_${to} GREATER RANK_${from})
      list(APPEND errors "${rel}: includes ${inc}: layer ${from} may not use ${to}, a layer above it")
    endif()
  endforeach()
endforeach()

if(errors)
  list(LENGTH errors n)
  string(REPLACE ";" "\n  " text "${errors}")
  message(FATAL_ERROR "check_layers: ${n} include(s) against the layers:\n  ${text}")
endif()
