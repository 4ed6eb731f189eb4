#pragma once
// The mapper component's configuration: the Mapper.* keys (docs/mapping.md, etc/mapper.conf) as
// overrides of the library's defaults (rc::mapping::MapperConfig{}, the one home of the
// defaults). An absent key keeps the default; a bad value is a ConfigError naming the key(s).
#include <rc/mapping/mapper.hpp>
#include <rc/runtime/component.hpp>

namespace rc::mappercomp {

// Throws rc::runtime::ConfigError naming the key.
rc::mapping::MapperConfig readMapperConfig(rc::runtime::Config& cfg);

}  // namespace rc::mappercomp
