char *setlocale(int, const char *);
