// Downstream program: only uses the public interface of wetdem::wetdem.
// It relies on the target to supply include paths and the C++17 requirement.
#include <wetdem/version.hpp>

int main() {
  return wetdem::version[0] != '\0' ? 0 : 1;
}
