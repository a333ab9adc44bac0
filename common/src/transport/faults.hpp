#pragma once
// Private to common/: the fault layer's writer wrapper (transport.hpp, "Fault injection").

#include <memory>
#include <string>

#include "scenebot/transport/transport.hpp"

namespace scenebot::transport::detail {
/// `inner` behind `rule`: samples dropped, held back, delayed and duplicated before `inner` sees them.
std::unique_ptr<WriterImpl> make_faulty_writer(std::unique_ptr<WriterImpl> inner, const FaultRule& rule,
                                               const std::string& topic, const SampleOps& ops);
}  // namespace scenebot::transport::detail
