void *dlopen(const char *, int); void *dlsym(void *, const char *); int dlclose(void *);
