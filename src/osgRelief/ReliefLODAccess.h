/* osgRelief: relief-texture imposters for OpenSceneGraph. */
#ifndef OSGRELIEF_RELIEFLODACCESS_H
#define OSGRELIEF_RELIEFLODACCESS_H 1

// Internal, not installed: what the library's own tests read of a ReliefLOD's private state.

#include <osgRelief/Export>

#include <cstddef>

namespace osgRelief {

class ReliefLOD;

namespace detail {

struct OSGRELIEF_EXPORT ReliefLODAccess
{
    /** How many cameras the node remembers a choice for (the clean-up of deleted ones). */
    static std::size_t camerasRemembered(const ReliefLOD& lod);
};

}
}

#endif
