#pragma once
// The type-erased glue between SceneBot's neutral message structs and each DDS vendor's generated
// types. Generated per type by idl/gen_wire.py; used only inside common/transport's backends.
// Pointers are void* so that no vendor header reaches this (widely included) file.

#include <cstddef>

namespace scenebot::msg {

/// Fast DDS glue: the fastddsgen PubSubType and conversions to and from its sample class.
struct FastTypeOps {
  void* (*make_type)();                           ///< new <Type>PubSubType (a TopicDataType)
  void* (*new_sample)();                          ///< new vendor sample
  void (*delete_sample)(void* sample);
  void (*to_wire)(const void* neutral, void* sample);
  void (*from_wire)(const void* sample, void* neutral);
};

/// Cyclone DDS glue: the idlc topic descriptor and conversions to and from its C struct.
struct CycloneTypeOps {
  const void* descriptor;                         ///< const dds_topic_descriptor_t*
  std::size_t sample_size;                        ///< sizeof the C struct
  /// Fills a zeroed C sample; sequences and strings are dds_alloc'ed (free with DDS_FREE_CONTENTS).
  void (*to_wire)(const void* neutral, void* sample);
  void (*from_wire)(const void* sample, void* neutral);
};

/// Everything a backend needs to carry one wire type. A null vendor pointer: that backend is not built.
struct TypeOps {
  const char* type_name;                          ///< registered DDS name, e.g. "scenebot::msg::dds_::RootState_"
  const FastTypeOps* fast;
  const CycloneTypeOps* cyclone;
};

}  // namespace scenebot::msg
