// tinyobjloader's implementation, compiled into the fuzz build's readers with the sanitizers and the coverage
// instrumentation, so that what read_obj calls is fuzzed too (the library itself links the system's shared copy).
// TINYOBJLOADER_USE_DOUBLE, as in the library.
#define TINYOBJLOADER_IMPLEMENTATION
#include <tiny_obj_loader.h>
