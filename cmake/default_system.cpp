// System<DefaultPolicies>, compiled once for the project's test, example and benchmark binaries
// that declare it extern (SUBSLAM_EXTERN_DEFAULT_SYSTEM): its members cost each unit that uses
// them about a third of its compile time otherwise (docs/reliability.md, "CI time").
#include "subslam/system/system.hpp"

template class subslam::System<subslam::DefaultPolicies>;
