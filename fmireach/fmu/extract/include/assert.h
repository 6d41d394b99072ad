#ifndef FMIREACH_ASSERT_H
#define FMIREACH_ASSERT_H
void fmireach_assert(int);
#define assert(e) fmireach_assert(e)
#endif
