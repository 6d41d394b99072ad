#ifndef FMIREACH_STDIO_H
#define FMIREACH_STDIO_H
#include <stddef.h>
#include <stdarg.h>
typedef struct fmireach_file FILE;
typedef long fpos_t;
extern FILE *stdout; extern FILE *stderr; extern FILE *stdin;
int printf(const char *, ...); int fprintf(FILE *, const char *, ...); int sprintf(char *, const char *, ...);
int snprintf(char *, size_t, const char *, ...); int vsnprintf(char *, size_t, const char *, va_list);
int vfprintf(FILE *, const char *, va_list); int vprintf(const char *, va_list);
int puts(const char *); int fputs(const char *, FILE *); int fflush(FILE *);
FILE *fopen(const char *, const char *); int fclose(FILE *);
#define EOF (-1)
#endif
