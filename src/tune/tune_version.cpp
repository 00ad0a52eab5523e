// Library marker: tuning (NLopt) sources live beside this file.
#include "pneutune/version.h"
