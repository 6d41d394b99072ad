#ifndef FMIREACH_INTTYPES_H
#define FMIREACH_INTTYPES_H
#include <stdint.h>
#define PRId8 "d"
#define PRIi8 "i"
#define PRIu8 "u"
#define PRId16 "d"
#define PRIi16 "i"
#define PRIu16 "u"
#define PRId32 "d"
#define PRIi32 "i"
#define PRIu32 "u"
#define PRIx32 "x"
#define PRId64 "ld"
#define PRIi64 "li"
#define PRIu64 "lu"
#define PRIx64 "lx"
#define SCNd64 "ld"
#define SCNu64 "lu"
#endif
