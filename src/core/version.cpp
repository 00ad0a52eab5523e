#include "pneutune/version.h"
