//! `exp`, `ln`, `ln_1p`, `exp_m1` and `sin_cos` in plain Rust: the same code,
//! and so the same bits, natively and in wasm, where the standard library's
//! versions are Rust's `libm` (a port of fdlibm, with a division per call)
//! instead of the platform's table-driven ones. The library uses these
//! everywhere (clippy.toml denies the platform's), so every result is
//! bit-identical across targets (tests/parallel.rs pins digests on both).
//!
//! Both are table-driven in the manner of Tang (ACM TOMS 15, 1989, and 16, 1990):
//!
//! * **exp.** `x = (128 m + j) ln2/128 + r` with `|r| ≤ ln2/256`, so
//!   `eˣ = 2^m · 2^(j/128) · eʳ`. `2^(j/128) = H_j (1 + T_j)` comes from a
//!   table of 128 double pairs (`H_j` the nearest double, `T_j` the relative
//!   remainder), `eʳ − 1 = p(r)` is Taylor's polynomial of degree 5 (the first
//!   term left out, `r⁶/6!`, is below `2⁻⁶⁰`), and
//!   `eˣ = s + s (T_j + p(r))` with `s = 2^m H_j`. `ln2/128` is split into a
//!   35-bit head (so `k · head` is exact for every `|k| < 2¹⁸`) and a tail.
//! * **ln.** `x = 2^k m` with `m ∈ [0.707, 1.414)`; the top 7 bits of the
//!   mantissa pick `J ∈ [91, 181]` with `J/128 ≈ 1/m`, and
//!   `ln x = k ln2 − ln(J/128) + ln(1 + r)`, `r = m J/128 − 1`, `|r| < 0.011`.
//!   Because `J/128` has 8 significant bits, `r` is computed *exactly*:
//!   `m = m_h + m_l` with `m_h` of 45 bits makes `m_h J/128` exact, and
//!   `r = (m_h J/128 − 1) + m_l J/128` is a sum of two exact terms whose exact
//!   sum is representable (a multiple of 2⁻⁶⁰ below 2⁻⁶). `ln(1 + r)` is
//!   Taylor's polynomial of degree 9 (error below 2⁻⁶⁷), `−ln(J/128)` and `ln2`
//!   are double-doubles with heads on the grid of 2⁻⁴³ (so `k ln2_hi +
//!   (−ln(J/128))_hi` is exact), the addition of `r` is error-free
//!   (FastTwoSum), and the one rounding that matters is the last addition.
//! * **ln_1p.** For `|z| < 2⁻⁷` the same polynomial in `z` (exact argument);
//!   otherwise `1 + z = u + e` exactly (TwoSum) and `ln(u + e)` is the `ln`
//!   above with `e/u` added to `r` to first order (`r_e (1 − r)`).
//! * **sin_cos.** Cody–Waite reduction by a four-part π/2 and Taylor
//!   polynomials on `[−π/4, π/4]` (see [`sin_cos`]).
//! * **exp_m1.** For `|x| < 2⁻⁷` Taylor's polynomial of degree 7 (error below
//!   2⁻⁶⁴ relative); otherwise `eˣ − 1 = (s − 1) + s (T_j + p(r))` with
//!   `s − 1` split exactly by TwoSum, so nothing cancels.
//!
//! In wasm, `exp`, `exp_m1`, `sin_cos` and the core of `ln`/`ln_1p` are
//! calls rather than inlined at each of their ~60 call sites: 4.6 kB less
//! of the gzipped package for 1–4% of the bandit rows' speed (inlining
//! changes no result: Rust never contracts or reorders float operations).
//!
//! The error analysis above bounds each function below 1 ulp. The tests
//! (`tests/fastmath.rs`) pin it against the standard library: within 1 ulp of
//! it (natively glibc, itself within about 0.5 ulp for exp and ln) over
//! millions of points covering the whole range, subnormals, ±∞ and NaN. Against
//! a 50-digit decimal reference on 10 000 points per function the largest
//! errors seen were 0.73 ulp (exp, near x = −707), 0.72 (exp_m1) and 0.50
//! (ln, ln_1p). The tables are printed by `scripts/fastmath_tables.py`
//! (60-digit decimal arithmetic); `scripts/fastmath-bench` times the functions.

const INV_LN2_N: f64 = f64::from_bits(0x40671547652b82fe);
const LN2_N_HI: f64 = f64::from_bits(0x3f762e42fefc0000);
const LN2_N_LO: f64 = f64::from_bits(0xbd3c610ca86c3899);
const LN2_HI: f64 = f64::from_bits(0x3fe62e42fefa3800);
const LN2_LO: f64 = f64::from_bits(0x3d2ef35793c76730);
/// `(bits(H_j), bits(T_j))` with `2^(j/128) = H_j (1 + T_j)`.
const EXP_TABLE: [(u64, u64); 128] = [
    (0x3ff0000000000000, 0x0000000000000000),
    (0x3ff0163da9fb3335, 0x3c9b3b4f1a88bf6e),
    (0x3ff02c9a3e778061, 0xbc7160139cd8dc5d),
    (0x3ff04315e86e7f85, 0xbc905e7a108766d1),
    (0x3ff059b0d3158574, 0x3c8cd2523567f613),
    (0x3ff0706b29ddf6de, 0xbc8bce8023f98efa),
    (0x3ff0874518759bc8, 0x3c60f74e61e6c861),
    (0x3ff09e3ecac6f383, 0x3c90a3e45b33d399),
    (0x3ff0b5586cf9890f, 0x3c979aa65d837b6d),
    (0x3ff0cc922b7247f7, 0x3c8eb51a92fdeffc),
    (0x3ff0e3ec32d3d1a2, 0x3c3ebe3d702f9cd1),
    (0x3ff0fb66affed31b, 0xbc6a033489906e0b),
    (0x3ff11301d0125b51, 0xbc9556522a2fbd0e),
    (0x3ff12abdc06c31cc, 0xbc5080ef8c4eea55),
    (0x3ff1429aaea92de0, 0xbc91c923b9d5f416),
    (0x3ff15a98c8a58e51, 0x3c80d3e3e95c55af),
    (0x3ff172b83c7d517b, 0xbc801b15eaa59348),
    (0x3ff18af9388c8dea, 0xbc8f1ff055de323d),
    (0x3ff1a35beb6fcb75, 0x3c8b898c3f1353bf),
    (0x3ff1bbe084045cd4, 0xbc96d99c7611eb26),
    (0x3ff1d4873168b9aa, 0x3c9aecf73e3a2f60),
    (0x3ff1ed5022fcd91d, 0xbc8fe782cb86389d),
    (0x3ff2063b88628cd6, 0x3c8a6f4144a6c38d),
    (0x3ff21f49917ddc96, 0x3c807a05b0e4047d),
    (0x3ff2387a6e756238, 0x3c968efde3a8a894),
    (0x3ff251ce4fb2a63f, 0x3c875e18f274487d),
    (0x3ff26b4565e27cdd, 0x3c80472b981fe7f2),
    (0x3ff284dfe1f56381, 0xbc96b87b3f71085e),
    (0x3ff29e9df51fdee1, 0x3c82f7e16d09ab31),
    (0x3ff2b87fd0dad990, 0xbc3d219b1a6fbffa),
    (0x3ff2d285a6e4030b, 0x3c8b3782720c0ab4),
    (0x3ff2ecafa93e2f56, 0x3c6e149289cecb8f),
    (0x3ff306fe0a31b715, 0x3c834d754db0abb6),
    (0x3ff32170fc4cd831, 0x3c864201e2ac744c),
    (0x3ff33c08b26416ff, 0x3c8fdd395dd3f84a),
    (0x3ff356c55f929ff1, 0xbc86a3803b8e5b04),
    (0x3ff371a7373aa9cb, 0xbc924aedcc4b5068),
    (0x3ff38cae6d05d866, 0xbc9907f81b512d8e),
    (0x3ff3a7db34e59ff7, 0xbc71d1e83e9436d2),
    (0x3ff3c32dc313a8e5, 0xbc991919b3ce1b15),
    (0x3ff3dea64c123422, 0x3c859f48a72a4c6d),
    (0x3ff3fa4504ac801c, 0xbc9312607a28698a),
    (0x3ff4160a21f72e2a, 0xbc58a78f4817895b),
    (0x3ff431f5d950a897, 0xbc7c2c9b67499a1b),
    (0x3ff44e086061892d, 0x3c4363ed60c2ac11),
    (0x3ff46a41ed1d0057, 0x3c9666093b0664ef),
    (0x3ff486a2b5c13cd0, 0x3c6ecce1daa10379),
    (0x3ff4a32af0d7d3de, 0x3c93ff8e3f0f1230),
    (0x3ff4bfdad5362a27, 0x3c7690cebb7aafb0),
    (0x3ff4dcb299fddd0d, 0x3c931dbdeb54e077),
    (0x3ff4f9b2769d2ca7, 0xbc8f94340071a38e),
    (0x3ff516daa2cf6642, 0xbc87deccdc93a349),
    (0x3ff5342b569d4f82, 0xbc78dec6bd0f385f),
    (0x3ff551a4ca5d920f, 0xbc861246ec7b5cf6),
    (0x3ff56f4736b527da, 0x3c93350518fdd78e),
    (0x3ff58d12d497c7fd, 0x3c7b98b72f8a9b05),
    (0x3ff5ab07dd485429, 0x3c9063e1e21c5409),
    (0x3ff5c9268a5946b7, 0x3c34c7855019c6ea),
    (0x3ff5e76f15ad2148, 0x3c9432e62b64c035),
    (0x3ff605e1b976dc09, 0xbc8ce44a6199769f),
    (0x3ff6247eb03a5585, 0xbc8c33c53bef4da8),
    (0x3ff6434634ccc320, 0xbc845378892be9ae),
    (0x3ff6623882552225, 0xbc93cedd78565858),
    (0x3ff68155d44ca973, 0x3c5710aa807e1964),
    (0x3ff6a09e667f3bcd, 0xbc93b3efbf5e2228),
    (0x3ff6c012750bdabf, 0xbc6a12ad8734b982),
    (0x3ff6dfb23c651a2f, 0xbc6367efb86da9ee),
    (0x3ff6ff7df9519484, 0xbc80dc3d54e08851),
    (0x3ff71f75e8ec5f74, 0xbc781f647e5a3ecf),
    (0x3ff73f9a48a58174, 0xbc86ee4ac08b7db0),
    (0x3ff75feb564267c9, 0xbc8619321e55e68a),
    (0x3ff780694fde5d3f, 0x3c909ccb5e09d4d3),
    (0x3ff7a11473eb0187, 0xbc7b32dcb94da51d),
    (0x3ff7c1ed0130c132, 0x3c94ecfd5467c06b),
    (0x3ff7e2f336cf4e62, 0x3c65ebe1abd66c55),
    (0x3ff80427543e1a12, 0xbc88a1c52fb3cf42),
    (0x3ff82589994cce13, 0xbc9369b6f13b3734),
    (0x3ff8471a4623c7ad, 0xbc805e843a19ff1e),
    (0x3ff868d99b4492ed, 0xbc94d450d872576e),
    (0x3ff88ac7d98a6699, 0x3c90ad675b0e8a00),
    (0x3ff8ace5422aa0db, 0x3c8db72fc1f0eab4),
    (0x3ff8cf3216b5448c, 0xbc65b6609cc5e7ff),
    (0x3ff8f1ae99157736, 0x3c7bf68359f35f44),
    (0x3ff9145b0b91ffc6, 0xbc93091fa71e3d83),
    (0x3ff93737b0cdc5e5, 0xbc5da9b88b6c1e29),
    (0x3ff95a44cbc8520f, 0xbc6c23f97c90b959),
    (0x3ff97d829fde4e50, 0xbc92434322f4f9aa),
    (0x3ff9a0f170ca07ba, 0xbc85ca6cd7668e4b),
    (0x3ff9c49182a3f090, 0x3c71affc2b91ce27),
    (0x3ff9e86319e32323, 0x3c6dd235e10a73bb),
    (0x3ffa0c667b5de565, 0xbc87c50422622263),
    (0x3ffa309bec4a2d33, 0x3c8b1c86e3e231d5),
    (0x3ffa5503b23e255d, 0xbc91bbd1d3bcbb15),
    (0x3ffa799e1330b358, 0x3c90cc319cee31d2),
    (0x3ffa9e6b5579fdbf, 0x3c8469846e735ab3),
    (0x3ffac36bbfd3f37a, 0xbc82dfcd978e9db4),
    (0x3ffae89f995ad3ad, 0x3c8c1a7792cb3387),
    (0x3ffb0e07298db666, 0xbc907b8f4ad1d9fa),
    (0x3ffb33a2b84f15fb, 0xbc55c3d956dcaeba),
    (0x3ffb59728de5593a, 0xbc90a40e3da6f640),
    (0x3ffb7f76f2fb5e47, 0xbc68d6f438ad9334),
    (0x3ffba5b030a1064a, 0xbc91eee26b588a35),
    (0x3ffbcc1e904bc1d2, 0x3c74ffd70a5fddcd),
    (0x3ffbf2c25bd71e09, 0xbc91bdfbfa9298ac),
    (0x3ffc199bdd85529c, 0x3c736eae30af0cb3),
    (0x3ffc40ab5fffd07a, 0x3c8ee3325c9ffd94),
    (0x3ffc67f12e57d14b, 0x3c84e08fd10959ac),
    (0x3ffc8f6d9406e7b5, 0x3c63cdaf384e1a67),
    (0x3ffcb720dcef9069, 0x3c676b2c6c921968),
    (0x3ffcdf0b555dc3fa, 0xbc808a1883ccb5d2),
    (0x3ffd072d4a07897c, 0xbc8fad5d3ffffa6f),
    (0x3ffd2f87080d89f2, 0xbc900dae3875a949),
    (0x3ffd5818dcfba487, 0x3c74a385a63d07a7),
    (0x3ffd80e316c98398, 0xbc82919e2040220f),
    (0x3ffda9e603db3285, 0x3c8e5a50d5c192ac),
    (0x3ffdd321f301b460, 0x3c843a59ac016b4b),
    (0x3ffdfc97337b9b5f, 0xbc82d52107b43e1f),
    (0x3ffe264614f5a129, 0xbc892ab93b470dc9),
    (0x3ffe502ee78b3ff6, 0x3c74b604603a88d3),
    (0x3ffe7a51fbc74c83, 0x3c83c5ec519d7271),
    (0x3ffea4afa2a490da, 0xbc8ff7128fd391f0),
    (0x3ffecf482d8e67f1, 0xbc8dae98e223747d),
    (0x3ffefa1bee615a27, 0x3c8ec3bc41aa2008),
    (0x3fff252b376bba97, 0x3c842b94c3a9eb32),
    (0x3fff50765b6e4540, 0x3c8a64a931d185ee),
    (0x3fff7bfdad9cbe14, 0xbc8e37bae43be3ed),
    (0x3fffa7c1819e90d8, 0x3c77893b4d91cd9d),
    (0x3fffd3c22b8f71f1, 0x3c5305c14160cc89),
];
/// `(J / 128, bits(hi), bits(lo))` for row `i` (mantissa bucket `b = (i + 53) mod 128`),
/// `hi + lo = −ln(J / 128)`, `hi` a multiple of 2⁻⁴³.
const LN_TABLE: [(f64, u64, u64); 128] = [
    (1.4140625, 0xbfd62c82f2b9c800, 0x3cfab42428375680),
    (1.40625, 0xbfd5d1bdbf580800, 0xbd1ca508d8e0f720),
    (1.3984375, 0xbfd5767717455800, 0xbd2362a4d5b6506d),
    (1.390625, 0xbfd51aad872df800, 0xbce684e49eb067d5),
    (1.3828125, 0xbfd4be5f95777800, 0xbd041b6993293ee0),
    (1.375, 0xbfd4618bc21c6000, 0x3d13d82f484c84cc),
    (1.3671875, 0xbfd404308686a800, 0x3cdc42f3ed820b3a),
    (1.359375, 0xbfd3a64c55694800, 0x3d20b1c686519460),
    (1.3515625, 0xbfd347dd9a988000, 0x3d25594dd4c58092),
    (1.34375, 0xbfd2e8e2bae12000, 0x3d267b1e99b72bd8),
    (1.3359375, 0xbfd2895a13de8800, 0x3d15ca14b6cfb03f),
    (1.328125, 0xbfd22941fbcf7800, 0xbd165a242853da76),
    (1.3203125, 0xbfd1c898c1699800, 0xbd1fafbc68e75404),
    (1.3125, 0xbfd1675cababa800, 0x3d1f1fc63382a8f0),
    (1.3125, 0xbfd1675cababa800, 0x3d1f1fc63382a8f0),
    (1.3046875, 0xbfd1058bf9ae4800, 0xbd26a8c4fd055a66),
    (1.296875, 0xbfd0a324e2739000, 0xbd0c6bee7ef4030e),
    (1.2890625, 0xbfd0402594b4d000, 0xbcf036b89ef42d7f),
    (1.28125, 0xbfcfb9186d5e4000, 0x3d0d572aab993c87),
    (1.2734375, 0xbfcef0adcbdc6000, 0x3d2b26b79c86af24),
    (1.2734375, 0xbfcef0adcbdc6000, 0x3d2b26b79c86af24),
    (1.265625, 0xbfce27076e2af000, 0xbd172f4f543fff10),
    (1.2578125, 0xbfcd5c216b4fc000, 0x3d21ba91bbca681b),
    (1.25, 0xbfcc8ff7c79aa000, 0x3d27794f689f8434),
    (1.2421875, 0xbfcbc286742d9000, 0x3d194eb0318bb78f),
    (1.2421875, 0xbfcbc286742d9000, 0x3d194eb0318bb78f),
    (1.234375, 0xbfcaf3c94e80c000, 0x3cba4e633fcd9066),
    (1.2265625, 0xbfca23bc1fe2b000, 0xbd258c64dc46c1ea),
    (1.21875, 0xbfc9525a9cf45000, 0xbd2ad1d904c1d4e3),
    (1.21875, 0xbfc9525a9cf45000, 0xbd2ad1d904c1d4e3),
    (1.2109375, 0xbfc87fa06520d000, 0x3d2bbdbf7fdbfa09),
    (1.203125, 0xbfc7ab890210e000, 0x3d2bdb9072534a58),
    (1.1953125, 0xbfc6d60fe719d000, 0xbd10e46aa3b2e266),
    (1.1953125, 0xbfc6d60fe719d000, 0xbd10e46aa3b2e266),
    (1.1875, 0xbfc5ff3070a79000, 0xbd1e9e439f105039),
    (1.1796875, 0xbfc526e5e3a1b000, 0xbd20de8b90075b8f),
    (1.1796875, 0xbfc526e5e3a1b000, 0xbd20de8b90075b8f),
    (1.171875, 0xbfc44d2b6ccb8000, 0x3d170cc16135783c),
    (1.1640625, 0xbfc371fc201e9000, 0x3cf178864d27543a),
    (1.1640625, 0xbfc371fc201e9000, 0x3cf178864d27543a),
    (1.15625, 0xbfc29552f81ff000, 0xbd248d301771c408),
    (1.1484375, 0xbfc1b72ad52f6000, 0xbd2e80a41811a396),
    (1.1484375, 0xbfc1b72ad52f6000, 0xbd2e80a41811a396),
    (1.140625, 0xbfc0d77e7cd09000, 0x3d0a699688e85bf4),
    (1.1328125, 0xbfbfec9131dbe000, 0xbd2575545ca333f2),
    (1.1328125, 0xbfbfec9131dbe000, 0xbd2575545ca333f2),
    (1.125, 0xbfbe27076e2b0000, 0x3d2a342c2af0003c),
    (1.1171875, 0xbfbc5e548f5bc000, 0xbd1d0c57585fbe06),
    (1.1171875, 0xbfbc5e548f5bc000, 0xbd1d0c57585fbe06),
    (1.109375, 0xbfba926d3a4ae000, 0x3d253935e85baac8),
    (1.109375, 0xbfba926d3a4ae000, 0x3d253935e85baac8),
    (1.1015625, 0xbfb8c345d631a000, 0x3d137c294d2f5668),
    (1.09375, 0xbfb6f0d28ae56000, 0xbd269737c93373da),
    (1.09375, 0xbfb6f0d28ae56000, 0xbd269737c93373da),
    (1.0859375, 0xbfb51b073f062000, 0x3d1f025b61c65e57),
    (1.0859375, 0xbfb51b073f062000, 0x3d1f025b61c65e57),
    (1.078125, 0xbfb341d7961be000, 0x3d2c5edaccf913df),
    (1.0703125, 0xbfb16536eea38000, 0x3d147c5e768fa309),
    (1.0703125, 0xbfb16536eea38000, 0x3d147c5e768fa309),
    (1.0625, 0xbfaf0a30c0118000, 0x3d2d599e83368e91),
    (1.0625, 0xbfaf0a30c0118000, 0x3d2d599e83368e91),
    (1.0546875, 0xbfab42dd71198000, 0x3d1c827ae5d6704c),
    (1.0546875, 0xbfab42dd71198000, 0x3d1c827ae5d6704c),
    (1.046875, 0xbfa77458f632c000, 0xbd2cfc4634f2a1ee),
    (1.0390625, 0xbfa39e87b9fec000, 0x3cf502b7f526feaa),
    (1.0390625, 0xbfa39e87b9fec000, 0x3cf502b7f526feaa),
    (1.03125, 0xbf9f829b0e780000, 0xbd2980267c7e09e4),
    (1.03125, 0xbf9f829b0e780000, 0xbd2980267c7e09e4),
    (1.0234375, 0xbf97b91b07d58000, 0xbd288d5493faa639),
    (1.0234375, 0xbf97b91b07d58000, 0xbd288d5493faa639),
    (1.015625, 0xbf8fc0a8b0fc0000, 0xbcdf1e7cf6d3a69c),
    (1.015625, 0xbf8fc0a8b0fc0000, 0xbcdf1e7cf6d3a69c),
    (1.0078125, 0xbf7fe02a6b100000, 0xbd19e23f0dda40e4),
    (1.0078125, 0xbf7fe02a6b100000, 0xbd19e23f0dda40e4),
    (1.0, 0x0000000000000000, 0x0000000000000000),
    (1.0, 0x0000000000000000, 0x0000000000000000),
    (0.9921875, 0x3f80101575890000, 0xbd10c76b999d2be8),
    (0.984375, 0x3f90205658938000, 0xbd23dc5b06e2f7d2),
    (0.9765625, 0x3f98492528c90000, 0xbd2aa0ba325a0c34),
    (0.96875, 0x3fa0415d89e74000, 0x3d0111c05cf1d753),
    (0.9609375, 0x3fa466aed42e0000, 0xbd2c167375bdfd28),
    (0.953125, 0x3fa894aa149fc000, 0xbd197995d05a267d),
    (0.9453125, 0x3faccb73cdddc000, 0xbd1a68f247d82807),
    (0.9375, 0x3fb08598b59e4000, 0xbd17e5dd7009902c),
    (0.9296875, 0x3fb2aa04a4472000, 0xbd20b6e8ae9c697d),
    (0.921875, 0x3fb4d3115d208000, 0xbcf53a2582f4e1ef),
    (0.9140625, 0x3fb700d30aeac000, 0x3cec1e8da99ded32),
    (0.9140625, 0x3fb700d30aeac000, 0x3cec1e8da99ded32),
    (0.90625, 0x3fb9335e5d594000, 0x3d23115c3abd47da),
    (0.8984375, 0x3fbb6ac88dad6000, 0xbd1390802bf768e5),
    (0.890625, 0x3fbda72763844000, 0x3d1a89401fa71733),
    (0.8828125, 0x3fbfe89139dbe000, 0xbd2534d64fa10afd),
    (0.8828125, 0x3fbfe89139dbe000, 0xbd2534d64fa10afd),
    (0.875, 0x3fc1178e8227e000, 0x3d21ef78ce2d07f2),
    (0.8671875, 0x3fc23d712a49c000, 0x3d100d238fd3df5c),
    (0.859375, 0x3fc365fcb0159000, 0x3cc62fa8234b7289),
    (0.859375, 0x3fc365fcb0159000, 0x3cc62fa8234b7289),
    (0.8515625, 0x3fc4913d8333b000, 0x3d25837954fdb678),
    (0.84375, 0x3fc5bf406b544000, 0xbd127023eb68981c),
    (0.8359375, 0x3fc6f0128b757000, 0xbd25118de59c21e1),
    (0.8359375, 0x3fc6f0128b757000, 0xbd25118de59c21e1),
    (0.828125, 0x3fc823c16551a000, 0x3d1e0ddb9a631e83),
    (0.8203125, 0x3fc95a5adcf70000, 0x3d07f22858a0ff6f),
    (0.8203125, 0x3fc95a5adcf70000, 0x3d07f22858a0ff6f),
    (0.8125, 0x3fca93ed3c8ae000, 0xbd28724350562169),
    (0.8046875, 0x3fcbd087383be000, 0xbd2d4bc4595412b6),
    (0.8046875, 0x3fcbd087383be000, 0xbd2d4bc4595412b6),
    (0.796875, 0x3fcd1037f2656000, 0xbd084a7e75b6f6e4),
    (0.7890625, 0x3fce530effe71000, 0x3cc212276041f430),
    (0.7890625, 0x3fce530effe71000, 0x3cc212276041f430),
    (0.78125, 0x3fcf991c6cb3b000, 0x3d1bcbecca0cdf30),
    (0.78125, 0x3fcf991c6cb3b000, 0x3d1bcbecca0cdf30),
    (0.7734375, 0x3fd07138604d5800, 0x3cf89cdb16ed4e91),
    (0.765625, 0x3fd1178e8227e800, 0xbd2c210e63a5f01c),
    (0.765625, 0x3fd1178e8227e800, 0xbd2c210e63a5f01c),
    (0.7578125, 0x3fd1bf99635a6800, 0x3d2ca6ed5147bdb7),
    (0.7578125, 0x3fd1bf99635a6800, 0x3d2ca6ed5147bdb7),
    (0.75, 0x3fd269621134d800, 0x3d2c93c1df5bb3b6),
    (0.75, 0x3fd269621134d800, 0x3d2c93c1df5bb3b6),
    (0.7421875, 0x3fd314f1e1d36000, 0xbd28e27ad3213cb8),
    (0.734375, 0x3fd3c25277333000, 0x3d183b54b606bd5c),
    (0.734375, 0x3fd3c25277333000, 0x3d183b54b606bd5c),
    (0.7265625, 0x3fd4718dc271c800, 0xbd2f27ce0967d675),
    (0.7265625, 0x3fd4718dc271c800, 0xbd2f27ce0967d675),
    (0.71875, 0x3fd522ae0738a000, 0x3d2ebe708164c759),
    (0.71875, 0x3fd522ae0738a000, 0x3d2ebe708164c759),
    (0.7109375, 0x3fd5d5bddf596000, 0xbd0a0b2a08a465dc),
    (0.7109375, 0x3fd5d5bddf596000, 0xbd0a0b2a08a465dc),
];

/// `1.5 · 2⁵²`: adding it rounds to an integer held in the low mantissa bits.
const SHIFT: f64 = 6_755_399_441_055_744.0;

/// `2ⁿ` for `n ∈ [−1022, 1023]`.
#[inline]
fn pow2(n: i64) -> f64 {
    f64::from_bits(((1023 + n) as u64) << 52)
}

/// `a + b = s + e` exactly, for `|a| ≥ |b|` or `a = 0` (Dekker).
#[inline]
fn fast_two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    (s, b - (s - a))
}

/// `a + b = s + e` exactly, for any finite `a`, `b` (Knuth).
#[inline]
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

/// `(m, H_j bits, T_j + p(r))` with `eˣ = 2^m H_j (1 + T_j + p(r))` (see
/// the module docs), for `|x| < 746`.
#[inline]
fn exp_reduce(x: f64) -> (i64, u64, f64) {
    let kd = x * INV_LN2_N + SHIFT;
    let ki = kd.to_bits() as i64 - SHIFT.to_bits() as i64;
    let kd = kd - SHIFT;
    let r = (x - kd * LN2_N_HI) - kd * LN2_N_LO;
    let (h, t) = EXP_TABLE[(ki & 127) as usize];
    let r2 = r * r;
    let p = r + r2 * (0.5 + r * (1.0 / 6.0)) + r2 * r2 * (1.0 / 24.0 + r * (1.0 / 120.0));
    (ki >> 7, h, f64::from_bits(t) + p)
}

/// `eˣ`, below 1 ulp (see the module docs); `exp(−∞) = 0`, `exp(NaN) = NaN`.
#[cfg_attr(target_arch = "wasm32", inline(never))]
pub fn exp(x: f64) -> f64 {
    if x.is_nan() || x.abs() >= 708.0 {
        return exp_edge(x);
    }
    let (m, h, tmp) = exp_reduce(x);
    let s = f64::from_bits(h.wrapping_add((m << 52) as u64));
    s + s * tmp
}

/// `|x| ≥ 708` and NaN: the scale `2^m` leaves the normal range, so it is
/// applied in two steps (below 2⁻¹⁰²² the product rounds twice, which stays
/// within 1 ulp of the subnormal grid).
#[cold]
fn exp_edge(x: f64) -> f64 {
    if x.is_nan() {
        return x;
    }
    if x > 710.0 {
        return f64::INFINITY;
    }
    if x < -746.0 {
        return 0.0;
    }
    let (m, h, tmp) = exp_reduce(x);
    let (m1, m2) = if m > 0 { (m - 1, 1) } else { (m + 1000, -1000) };
    let s = f64::from_bits(h.wrapping_add((m1 << 52) as u64));
    (s + s * tmp) * pow2(m2)
}

/// `eˣ − 1`, below 1 ulp; `exp_m1(−∞) = −1`.
#[cfg_attr(target_arch = "wasm32", inline(never))]
pub fn exp_m1(x: f64) -> f64 {
    let a = x.abs();
    if a < 0.0078125 {
        if a < 5.551_115_123_125_783e-17 {
            // |x| < 2⁻⁵⁴: eˣ − 1 rounds to x (and keeps the sign of −0).
            return x;
        }
        // Taylor to x⁷/7!; the first term left out is below 2⁻⁶⁴ |x|.
        let x2 = x * x;
        let q = 0.5
            + x * (1.0 / 6.0)
            + x2 * (1.0 / 24.0 + x * (1.0 / 120.0))
            + x2 * x2 * (1.0 / 720.0 + x * (1.0 / 5040.0));
        return x + x2 * q;
    }
    if x.is_nan() || a >= 708.0 || x < -38.0 {
        // eˣ < 2⁻⁵⁴ for x < −38, so eˣ − 1 rounds to −1; above 708, eˣ − 1 = eˣ.
        return if x > 0.0 {
            exp(x)
        } else if x.is_nan() {
            x
        } else {
            -1.0
        };
    }
    let (m, h, tmp) = exp_reduce(x);
    let s = f64::from_bits(h.wrapping_add((m << 52) as u64));
    let (hi, lo) = two_sum(s, -1.0);
    hi + (lo + s * tmp)
}

/// `ln(1 + r) − r` for `|r| < 0.011`: Taylor to `r⁹/9` (error below 2⁻⁶⁷).
#[inline]
fn ln1p_tail(r: f64) -> f64 {
    let r2 = r * r;
    let a = -0.5 + r * (1.0 / 3.0);
    let b = -0.25 + r * (1.0 / 5.0);
    let c = -1.0 / 6.0 + r * (1.0 / 7.0);
    let d = -0.125 + r * (1.0 / 9.0);
    let r4 = r2 * r2;
    r2 * (a + r2 * b + r4 * (c + r2 * d))
}

/// The bits of 0.70703125: `x − OFFSET` (as bits) splits `x = 2^k m` with
/// `m ∈ [0.70703125, 1.4140625)` and gives the table row in its top mantissa bits.
const OFFSET: u64 = 0x3fe6_a000_0000_0000;

/// `ln(2^(e_adj) · x + e)` for a positive normal `x` given by its bits and
/// `|e| ≤ ulp(x)/2` scaled likewise (see the module docs).
#[cfg_attr(target_arch = "wasm32", inline(never))]
fn ln_core(bits: u64, e_adj: i64, e: f64) -> f64 {
    let tmp = bits.wrapping_sub(OFFSET);
    let row = ((tmp >> 45) & 127) as usize;
    let k = (tmp as i64 >> 52) + e_adj;
    let mbits = bits.wrapping_sub(tmp & (0xfff << 52));
    let (invc, logc_hi, logc_lo) = LN_TABLE[row];
    let (logc_hi, logc_lo) = (f64::from_bits(logc_hi), f64::from_bits(logc_lo));
    let m = f64::from_bits(mbits);
    let mh = f64::from_bits(mbits & !0xff);
    let r = (mh * invc - 1.0) + (m - mh) * invc;
    // The first-order effect of e: ln(1 + r + ε) ≈ ln(1 + r) + ε (1 − r).
    let re = if e != 0.0 && k < 1000 {
        let eps = e * pow2(-k) * invc;
        eps - eps * r
    } else {
        0.0
    };
    let kd = k as f64;
    // Exact: both terms are multiples of 2⁻⁴³ and |t| < 2¹⁰.
    let t = kd * LN2_HI + logc_hi;
    // Exact: t = 0, or the exponent of t is at least that of r (|t| > 0.3
    // for k ≠ 0; for k = 0 checked bucket by bucket when the table was made).
    let (s, e2) = fast_two_sum(t, r);
    s + (((kd * LN2_LO + logc_lo) + e2) + (ln1p_tail(r) + re))
}

/// `ln x`, below 1 ulp; `ln 0 = −∞`, `ln(x < 0) = NaN`.
#[inline]
pub fn ln(x: f64) -> f64 {
    let bits = x.to_bits();
    // Positive normal and finite: exponent field in [1, 2046], sign 0.
    if bits.wrapping_sub(1 << 52) >= (0x7ff << 52) - (1 << 52) {
        return ln_edge(x);
    }
    ln_core(bits, 0, 0.0)
}

#[cold]
fn ln_edge(x: f64) -> f64 {
    if x.is_nan() || x < 0.0 {
        f64::NAN
    } else if x == 0.0 {
        f64::NEG_INFINITY
    } else if x.is_infinite() {
        x
    } else {
        // Subnormal: scale by 2⁵² (exact) into the normal range.
        ln_core((x * pow2(52)).to_bits(), -52, 0.0)
    }
}

/// `ln(1 + z)`, below 1 ulp; `ln_1p(−1) = −∞`, `ln_1p(z < −1) = NaN`.
#[inline]
pub fn ln_1p(z: f64) -> f64 {
    if z.abs() < 0.0078125 {
        return z + ln1p_tail(z);
    }
    if z.is_nan() || z <= -1.0 || z == f64::INFINITY {
        return if z.to_bits() == (-1.0f64).to_bits() {
            f64::NEG_INFINITY
        } else if z == f64::INFINITY {
            z
        } else {
            f64::NAN
        };
    }
    // 1 + z = u + e exactly; u ≥ 2⁻⁵³ is normal.
    let (u, e) = two_sum(1.0, z);
    ln_core(u.to_bits(), 0, e)
}

/// `max(a, b)` as `f64::max` defines it (IEEE 754 maxNum: a NaN operand
/// gives the other one), written as a comparison so that it is inlined on
/// every target. wasm has no instruction with these semantics (its `f64.max`
/// propagates NaN), so `f64::max` there is a call to a `fmax` routine at each
/// of its uses; the solver's loops over the arms take two per arm. On ties
/// (`+0` and `−0`) it returns `a`, on both targets.
#[inline]
pub fn max(a: f64, b: f64) -> f64 {
    if a < b || a.is_nan() {
        b
    } else {
        a
    }
}

/// `min(a, b)` as `f64::min` defines it (a NaN operand gives the other one),
/// inlined on every target (see [`max`]); on ties it returns `a`.
#[inline]
pub fn min(a: f64, b: f64) -> f64 {
    if b < a || a.is_nan() {
        b
    } else {
        a
    }
}

/// `π/2 = P1 + P2 + P3 + P4` to about 160 bits; P1, P2 and P3 have 33 significant
/// bits, so `k·P1`, `k·P2`, `k·P3` are exact for `|k| < 2²⁰`.
const PIO2_1: f64 = f64::from_bits(0x3ff921fb54400000);
const PIO2_2: f64 = f64::from_bits(0x3dd0b4611a600000);
const PIO2_3: f64 = f64::from_bits(0x3ba3198a2e000000);
const PIO2_4: f64 = f64::from_bits(0x397b839a252049c1);
const TWO_OVER_PI: f64 = f64::from_bits(0x3fe45f306dc9c883);
/// The largest `|x|` reduced here: `2¹⁹·π/2`, so that `|k| < 2²⁰`.
const SIN_COS_MAX: f64 = 823_549.664_582_642_7;

/// `(sin x, cos x)`, each below 1 ulp for `|x| ≤ 2¹⁹·π/2 ≈ 8.2·10⁵`.
///
/// `x = k·π/2 + r` with `|r| ≤ π/4 (1 + 2⁻⁵⁰)`: `k = round(2x/π)` and
/// `r = r_hi + r_lo` from the four-part π/2 above, where `x − k·P1` is exact
/// (Sterbenz) and the next two subtractions are error-free (TwoSum), so r
/// carries about 120 correct bits even where `x` is close to a multiple of
/// π/2. Then `sin r = r_hi + (r_hi z S(z) + r_lo (1 − z/2))` and
/// `cos r = w + (((1 − w) − z/2) + (z² C(z) − r_hi r_lo))` with
/// `z = r_hi²`, `w = 1 − z/2` (its rounding error recovered exactly), and
/// S, C Taylor's series of `(sin r − r)/r³` and `(cos r − 1 + r²/2)/r⁴` to
/// `r¹⁷` and `r¹⁸` (the first terms left out are below 2⁻⁶³ relative).
/// The quadrant `k mod 4` permutes and negates the pair.
///
/// Beyond `2¹⁹·π/2` (and for ±∞, NaN) this is the platform's `sin_cos`, whose
/// last bit may differ between native and wasm: no input of eppo comes near
/// it (angles are `2πu` for a uniform u, and pendulum angles grow by at
/// most 0.4 rad per step).
#[cfg_attr(target_arch = "wasm32", inline(never))]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.is_nan() || x.abs() > SIN_COS_MAX {
        return sin_cos_edge(x);
    }
    if x.abs() < 7.450_580_596_923_828e-9 {
        // |x| < 2⁻²⁷: sin x = x and cos x = 1 after rounding (keeps −0).
        return (x, 1.0);
    }
    let kd = x * TWO_OVER_PI + SHIFT;
    let quadrant = kd.to_bits() & 3;
    let k = kd - SHIFT;
    let t = x - k * PIO2_1;
    let (u, e1) = two_sum(t, -(k * PIO2_2));
    let (v, e2) = two_sum(u, -(k * PIO2_3));
    let (r, r_lo) = fast_two_sum(v, (e1 + e2) - k * PIO2_4);
    let z = r * r;
    let z2 = z * z;
    // (sin r − r)/r³ = Σ_{j≥0} (−1)^{j+1} z^j/(2j+3)!, to z⁷.
    let s = -1.0 / 6.0
        + z * (1.0 / 120.0)
        + z2 * (-1.0 / 5040.0 + z * (1.0 / 362_880.0))
        + z2 * z2
            * ((-1.0 / 39_916_800.0 + z * (1.0 / 6_227_020_800.0))
                + z2 * (-1.0 / 1_307_674_368_000.0 + z * (1.0 / 355_687_428_096_000.0)));
    // (cos r − 1 + r²/2)/r⁴ = Σ_{j≥0} (−1)^j z^j/(2j+4)!, to z⁷.
    let c = 1.0 / 24.0
        + z * (-1.0 / 720.0)
        + z2 * (1.0 / 40_320.0 + z * (-1.0 / 3_628_800.0))
        + z2 * z2
            * ((1.0 / 479_001_600.0 + z * (-1.0 / 87_178_291_200.0))
                + z2 * (1.0 / 20_922_789_888_000.0 + z * (-1.0 / 6_402_373_705_728_000.0)));
    let hz = 0.5 * z;
    let sin = r + (r * z * s + r_lo * (1.0 - hz));
    let w = 1.0 - hz;
    let cos = w + (((1.0 - w) - hz) + (z2 * c - r * r_lo));
    match quadrant {
        0 => (sin, cos),
        1 => (cos, -sin),
        2 => (-sin, -cos),
        _ => (-cos, sin),
    }
}

/// `sin x` (see [`sin_cos`]).
#[inline]
pub fn sin(x: f64) -> f64 {
    sin_cos(x).0
}

/// `cos x` (see [`sin_cos`]).
#[inline]
pub fn cos(x: f64) -> f64 {
    sin_cos(x).1
}

#[cold]
#[allow(clippy::disallowed_methods)] // the one documented fallback to the platform
fn sin_cos_edge(x: f64) -> (f64, f64) {
    x.sin_cos()
}

#[cfg(test)]
mod tests {
    use super::{max, min};
    use wasm_bindgen_test::wasm_bindgen_test;

    /// `max`/`min` are `f64::max`/`f64::min` (IEEE maxNum/minNum): the larger
    /// or smaller of two numbers, the other operand for one NaN, NaN for two;
    /// on the tie of `+0` and `−0` the first operand.
    #[wasm_bindgen_test(unsupported = test)]
    fn max_and_min_are_the_standard_librarys() {
        let xs = [
            -f64::INFINITY,
            -1e308,
            -1.5,
            -f64::MIN_POSITIVE,
            0.0,
            1e-310,
            2.0,
            f64::MAX,
            f64::INFINITY,
            f64::NAN,
        ];
        for &a in &xs {
            for &b in &xs {
                let (hi, lo) = (max(a, b), min(a, b));
                if a.is_nan() && b.is_nan() {
                    assert!(hi.is_nan() && lo.is_nan());
                } else {
                    assert_eq!(hi.to_bits(), a.max(b).to_bits(), "max({a}, {b})");
                    assert_eq!(lo.to_bits(), a.min(b).to_bits(), "min({a}, {b})");
                }
            }
        }
        assert_eq!(max(-0.0, 0.0).to_bits(), (-0.0f64).to_bits());
        assert_eq!(max(0.0, -0.0).to_bits(), 0f64.to_bits());
        assert_eq!(min(0.0, -0.0).to_bits(), 0f64.to_bits());
    }
}
