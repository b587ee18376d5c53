# vdb_photon — which source files get the OpenVDB precompiled header (src/io/vdb_templates.h).
#
# The header is precompiled once, for vdbphoton_core; vdbp_openvdb_pch(<target>) makes another
# target that links the core reuse it (one precompilation costs about 15 s). The precompiled
# header is large (about 240 MB with GCC): including it costs a file that never touches OpenVDB
# about 2 s of a 0.3 s compile, so vdbp_pch_only_where_openvdb(<target>) marks the target's
# sources that do not reach an <openvdb/...> include, directly or through the project's own
# headers, with SKIP_PRECOMPILE_HEADERS. A wrong guess costs compile time only: a file without
# the header that does use a grid compiles OpenVDB's classes itself, as without the header.

# Sets <out> to TRUE when <file>, or a project header it includes ("..." includes found under
# src/, tests/ or beside the file), includes <openvdb/...>. Results are memoised per file.
function(vdbp_reaches_openvdb file out)
  get_property(known GLOBAL PROPERTY "VDBP_REACHES_OPENVDB:${file}" SET)
  if(known)
    get_property(result GLOBAL PROPERTY "VDBP_REACHES_OPENVDB:${file}")
    set(${out} ${result} PARENT_SCOPE)
    return()
  endif()
  set_property(GLOBAL PROPERTY "VDBP_REACHES_OPENVDB:${file}" FALSE)  # stops include cycles
  set(result FALSE)
  get_filename_component(here "${file}" DIRECTORY)
  file(STRINGS "${file}" includes REGEX "^[ \t]*#[ \t]*include")
  foreach(line IN LISTS includes)
    if(line MATCHES "<openvdb/")
      set(result TRUE)
      break()
    endif()
    if(NOT line MATCHES "\"([^\"]+)\"")
      continue()
    endif()
    set(name "${CMAKE_MATCH_1}")
    foreach(dir "${here}" "${PROJECT_SOURCE_DIR}/src" "${PROJECT_SOURCE_DIR}/tests")
      if(EXISTS "${dir}/${name}")
        vdbp_reaches_openvdb("${dir}/${name}" sub)
        if(sub)
          set(result TRUE)
        endif()
        break()
      endif()
    endforeach()
    if(result)
      break()
    endif()
  endforeach()
  set_property(GLOBAL PROPERTY "VDBP_REACHES_OPENVDB:${file}" ${result})
  set(${out} ${result} PARENT_SCOPE)
endfunction()

# Marks <target>'s C++ sources that do not reach OpenVDB with SKIP_PRECOMPILE_HEADERS.
function(vdbp_pch_only_where_openvdb target)
  get_target_property(sources ${target} SOURCES)
  get_target_property(source_dir ${target} SOURCE_DIR)
  foreach(src IN LISTS sources)
    if(NOT src MATCHES "\\.(cpp|cc)$")
      continue()
    endif()
    if(NOT IS_ABSOLUTE "${src}")
      set(src "${source_dir}/${src}")
    endif()
    vdbp_reaches_openvdb("${src}" uses)
    if(NOT uses)
      set_source_files_properties("${src}" TARGET_DIRECTORY ${target}
                                  PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
    endif()
  endforeach()
endfunction()

# <target> (which links vdbphoton_core) reuses the core's precompiled header in its files that
# reach OpenVDB. Reuse needs the same compiler flags as the core's; the targets here only add
# include directories and definitions the header does not see.
function(vdbp_openvdb_pch target)
  target_precompile_headers(${target} REUSE_FROM vdbphoton_core)
  vdbp_pch_only_where_openvdb(${target})
endfunction()
