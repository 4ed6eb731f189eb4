// Built when rc_registration is not part of the tree: the modes that need ICP say so.
#include <rc/mapping/registrar.hpp>

#include <stdexcept>

namespace rc::mapping {

std::shared_ptr<Registrar> makeRegistrar(const RegistrationSettings& settings) {
  settings.validate();
  throw std::invalid_argument("this build has no rc_registration: only mode 'odometry' is available");
}

}  // namespace rc::mapping
