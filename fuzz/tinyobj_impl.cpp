// tinyobjloader's implementation, compiled into the fuzz build's readers with the sanitizers and the coverage
// instrumentation, so that the oracle the obj target holds read_obj to is fuzzed too (the tests link the system's
// shared copy).
// TINYOBJLOADER_USE_DOUBLE, as in the library.
#define TINYOBJLOADER_IMPLEMENTATION
#include <tiny_obj_loader.h>
