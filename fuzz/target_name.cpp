// The name of the reader a fuzz target runs (see read_fuzzer.cpp): the compile definition MORPHCL_FUZZ_TARGET.
#ifndef MORPHCL_FUZZ_TARGET
#error "MORPHCL_FUZZ_TARGET names the reader to fuzz"
#endif
#define MORPHCL_FUZZ_STRING2(x) #x
#define MORPHCL_FUZZ_STRING(x) MORPHCL_FUZZ_STRING2(x)

extern const char morphcl_fuzz_target[] = MORPHCL_FUZZ_STRING(MORPHCL_FUZZ_TARGET);
