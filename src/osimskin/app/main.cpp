#include <cstdio>
int main() { std::puts("osimskin"); return 0; }
