int isdigit(int); int isspace(int); int isalpha(int); int isalnum(int); int tolower(int); int toupper(int);
