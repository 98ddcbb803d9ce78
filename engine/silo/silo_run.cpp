#include "silo/silo_run.hpp"
