// Asio's implementation, compiled once (BOOST_ASIO_SEPARATE_COMPILATION): every other file that
// includes Asio sees declarations only, which keeps the build fast on a 2-core laptop.
#include <boost/asio/impl/src.hpp>
