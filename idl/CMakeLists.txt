# Wire types: every .idl here is compiled at build time by fastddsgen (C++), idlc (C) and
# gen_wire.py (vendor-neutral structs + glue). Nothing generated is committed.
set(SCENEBOT_IDL_FILES
  ${CMAKE_CURRENT_SOURCE_DIR}/unitree_hg.idl
  ${CMAKE_CURRENT_SOURCE_DIR}/scenebot.idl)
set(gen ${CMAKE_CURRENT_BINARY_DIR}/gen)

set(neutral_outputs ${gen}/include/scenebot/msg/all_types.hpp)
set(msg_sources "")
set(fast_sources "")
set(cyclone_sources "")
foreach(idl ${SCENEBOT_IDL_FILES})
  get_filename_component(stem ${idl} NAME_WE)
  list(APPEND neutral_outputs
    ${gen}/include/scenebot/msg/${stem}.hpp ${gen}/include/scenebot/msg/${stem}_fill.hpp
    ${gen}/src/${stem}_fastdds.cpp ${gen}/src/${stem}_cyclonedds.cpp ${gen}/src/${stem}_type_ops.cpp)
  list(APPEND msg_sources ${gen}/src/${stem}_type_ops.cpp)
  if(SCENEBOT_WITH_FASTDDS)
    # ${stem}.cxx (the types and their accessors) is compiled inside the glue ${stem}_fastdds.cpp,
    # which includes it so the accessors inline into the conversions (gen_wire.py says why).
    add_custom_command(OUTPUT ${gen}/fastdds/${stem}.cxx ${gen}/fastdds/${stem}PubSubTypes.cxx
                              ${gen}/fastdds/${stem}.h ${gen}/fastdds/${stem}PubSubTypes.h
      COMMAND ${CMAKE_COMMAND} -E make_directory ${gen}/fastdds
      COMMAND ${FASTDDSGEN} -replace -d ${gen}/fastdds ${idl} > ${gen}/fastdds/${stem}.log
      DEPENDS ${idl} COMMENT "fastddsgen ${stem}.idl" VERBATIM)
    list(APPEND fast_sources ${gen}/fastdds/${stem}PubSubTypes.cxx)
    # (-fno-semantic-interposition: in position-independent code GCC would not inline an exported
    # function, which the accessors are)
    set_source_files_properties(${gen}/src/${stem}_fastdds.cpp PROPERTIES
      OBJECT_DEPENDS ${gen}/fastdds/${stem}.cxx COMPILE_OPTIONS "-fno-semantic-interposition")
    list(APPEND msg_sources ${gen}/src/${stem}_fastdds.cpp)
  endif()
  if(SCENEBOT_WITH_CYCLONEDDS)
    add_custom_command(OUTPUT ${gen}/cyclonedds/${stem}.c ${gen}/cyclonedds/${stem}.h
      COMMAND ${CMAKE_COMMAND} -E make_directory ${gen}/cyclonedds
      COMMAND ${IDLC} -o ${gen}/cyclonedds ${idl}
      DEPENDS ${idl} COMMENT "idlc ${stem}.idl" VERBATIM)
    list(APPEND cyclone_sources ${gen}/cyclonedds/${stem}.c)
    list(APPEND msg_sources ${gen}/src/${stem}_cyclonedds.cpp)
  endif()
endforeach()

add_custom_command(OUTPUT ${neutral_outputs}
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/gen_wire.py ${gen} ${SCENEBOT_IDL_FILES}
  DEPENDS ${SCENEBOT_IDL_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/gen_wire.py
  COMMENT "gen_wire.py: neutral wire structs and vendor glue" VERBATIM)

# Vendor generators do not write to our warning standard.
set_source_files_properties(${fast_sources} ${cyclone_sources} PROPERTIES COMPILE_OPTIONS "-w")

add_library(scenebot_msgs STATIC ${msg_sources} ${fast_sources} ${cyclone_sources})
add_library(scenebot::msgs ALIAS scenebot_msgs)
target_include_directories(scenebot_msgs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include ${gen}/include)
# the vendors' generated code (fastdds/, cyclonedds/) is not written to our warning standard
target_include_directories(scenebot_msgs SYSTEM PRIVATE ${gen})
target_compile_definitions(scenebot_msgs PUBLIC
  SCENEBOT_WITH_FASTDDS=$<BOOL:${SCENEBOT_WITH_FASTDDS}>
  SCENEBOT_WITH_CYCLONEDDS=$<BOOL:${SCENEBOT_WITH_CYCLONEDDS}>)
if(SCENEBOT_WITH_FASTDDS)
  target_link_libraries(scenebot_msgs PRIVATE fastrtps fastcdr)
endif()
if(SCENEBOT_WITH_CYCLONEDDS)
  target_link_libraries(scenebot_msgs PRIVATE CycloneDDS::ddsc)
endif()
