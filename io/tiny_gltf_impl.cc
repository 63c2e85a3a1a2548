// tinygltf's implementation, compiled once (the header is Debian's libtinygltf-dev). Images are
// neither decoded nor written: keyfit reads and writes animations.
#define TINYGLTF_IMPLEMENTATION
#include <tiny_gltf.h>
