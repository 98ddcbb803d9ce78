#pragma once
// Prometheus text exposition of the queue: depth by state, outcomes of attempts, workers.
#include <string>

#include "store/store.hpp"

namespace granary::server {

std::string prometheus_metrics(Store& store);

}  // namespace granary::server
