#ifndef FMIREACH_STDLIB_H
#define FMIREACH_STDLIB_H
#include <stddef.h>
void *malloc(size_t); void *calloc(size_t, size_t); void *realloc(void *, size_t); void free(void *);
void abort(void); void exit(int); int abs(int); long labs(long); int atoi(const char *);
double atof(const char *); double strtod(const char *, char **); long strtol(const char *, char **, int);
char *getenv(const char *);
void qsort(void *, size_t, size_t, int (*)(const void *, const void *));
#define EXIT_SUCCESS 0
#define EXIT_FAILURE 1
#endif
