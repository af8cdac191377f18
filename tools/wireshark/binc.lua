-- binc.lua: a Wireshark dissector for binc's private OLSR messages (types
-- 128-137: BEACON, BINC HELLO, C-HELLO, CMN, HTC, CLUSTER_STATE, CIA,
-- TIER_HELLO, TIER_HTC).
--
-- Wireshark's own OLSR dissector keeps the packet and message headers and
-- shows these bodies as opaque data; this post-dissector walks the same
-- OLSR packet (UDP port 698) and adds a "BINC" tree with every field of
-- every private message, named and with units, routing and control data
-- grouped as in docs/messages.md.
--
--   tshark -X lua_script:tools/wireshark/binc.lua -r run.pcap -V
--   tshark -X lua_script:tools/wireshark/binc.lua -r run.pcap -Y 'binc.cmn.rank == 1'
--
-- Install for Wireshark: copy this file into ~/.local/lib/wireshark/plugins/.
-- Field names: binc.msg.* (header), binc.hello.*, binc.chello.*, binc.cmn.*,
-- binc.htc.*, binc.cs.* (CLUSTER_STATE), binc.cia.*, binc.tier.* (TIER_HELLO),
-- binc.thtc.* (TIER_HTC),
-- binc.beacon.*; a body
-- shorter than its counts say gets the expert info binc.malformed.
--
-- How it is built: LAYOUTS below holds one layout per message type, copied
-- row for row from the tables of docs/messages.md (offset, size, R/C and
-- the field's text there), each row also naming the Wireshark fields that
-- show it. One generic function, dissect_body, reads any layout; there is
-- no per-type code. The rows are checked when the script loads: each starts
-- where the one before it ends, and a list row sits right after the fixed
-- part with the size of one entry. To change a message, change its table
-- in docs/messages.md and the Rust field tables under crates/wire/src/
-- (a Rust test keeps those two equal), then the same rows here.

local binc = Proto("binc", "BINC (binc's OLSR private messages)")

local NAMES = {
  [128] = "BEACON", [129] = "BINC HELLO", [131] = "C-HELLO", [132] = "CMN",
  [133] = "HTC", [134] = "CLUSTER_STATE", [135] = "CIA",
  [136] = "TIER_HELLO", [137] = "TIER_HTC",
}
local LINK_TYPES = { [0] = "UNSPEC", [1] = "ASYM", [2] = "SYM", [3] = "LOST" }
local NEIGH_TYPES = { [0] = "NOT", [1] = "SYM", [2] = "MPR" }

-- What a row shows: a list of parts { ProtoField, offset in the row, size }.
-- Most rows show one field; an x, y pair shows two, a byte of flags one per
-- bit. The helpers register each ProtoField under "binc." .. abbr.
local f = binc.fields
local function reg(abbr, p) f[abbr] = p; return p end
local function u8(abbr, name, vals)
  return { { reg(abbr, ProtoField.uint8("binc." .. abbr, name, base.DEC, vals)), 0, 1 } }
end
local function u16(abbr, name) return { { reg(abbr, ProtoField.uint16("binc." .. abbr, name, base.DEC)), 0, 2 } } end
local function ip(abbr, name) return { { reg(abbr, ProtoField.ipv4("binc." .. abbr, name)), 0, 4 } } end
local function f32(abbr, name) return { { reg(abbr, ProtoField.float("binc." .. abbr, name)), 0, 4 } } end
local function hex(abbr, name) return { { reg(abbr, ProtoField.uint8("binc." .. abbr, name, base.HEX)), 0, 1 } } end
-- Two binary32 side by side: x at the row's offset, y 4 bytes on.
local function xy(ax, nx, ay, ny) return { f32(ax, nx)[1], { f32(ay, ny)[1][1], 4, 4 } } end
-- One byte read through masks: each { abbr, name, mask[, value names] }.
local function bits(list)
  local parts = {}
  for _, b in ipairs(list) do
    parts[#parts + 1] = { reg(b[1], ProtoField.uint8("binc." .. b[1], b[2], base.HEX, b[4], b[3])), 0, 1 }
  end
  return parts
end
-- Reserved bytes, and the header bytes Wireshark's OLSR tree already shows.
local UNSHOWN = {}

local R, C = "R", "C"

-- The message header (docs/messages.md, "Message header"). It has no R/C
-- column: its fields go straight under the message's tree.
local HEADER = {
  { 0, 1, nil, "Message Type", u8("msg.type", "Message type", NAMES) },
  { 1, 1, nil, "Vtime: validity, mantissa/exponent of section 18.3 (`C (1 + a/16) 2^b`, C = 1/16 s)", UNSHOWN },
  { 2, 2, nil, "Message Size: header and body, bytes", UNSHOWN },
  { 4, 4, nil, "Originator Address", ip("msg.originator", "Originator") },
  { 8, 1, nil, "Time To Live", u8("msg.ttl", "Time to live") },
  { 9, 1, nil, "Hop Count", u8("msg.hops", "Hop count") },
  { 10, 2, nil, "Message Sequence Number", u16("msg.seq", "Message sequence number") },
}

-- The bodies. A layout has `fixed`, the rows of the fixed part, and, for a
-- body with repeated entries, `list`: the docs' row for the entries
-- (offset, "size count", R/C, text), the rows of one entry (`entry`), and
-- the label of an entry's subtree (`label`, followed by the address in the
-- entry's first 4 bytes; without a label the entry's fields sit directly
-- in the tree). Rows marked `count` hold the number of entries; with more
-- than one (HTC), the entries of the first count come first, and a row's
-- `by_count` gives what it shows in the entries of each count.
local LAYOUTS = {
  [128] = { -- BEACON (its R/C column in the docs spells C "control")
    fixed = {
      { 0, 4, C, "position x, IEEE 754 binary32, m", f32("beacon.pos_x", "Position x (m)") },
      { 4, 4, C, "position y, binary32, m", f32("beacon.pos_y", "Position y (m)") },
      { 8, 4, C, "velocity x, binary32, m/s", f32("beacon.vel_x", "Velocity x (m/s)") },
      { 12, 4, C, "velocity y, binary32, m/s", f32("beacon.vel_y", "Velocity y (m/s)") },
    },
  },
  [129] = { -- BINC HELLO
    fixed = {
      { 0, 2, R, "connectivity degree c_i (rounds >= 2: unclustered symmetric neighbours only)",
        u16("hello.degree", "Connectivity degree") },
      { 2, 1, R, "state: bit 0 clustered, bit 1 head",
        bits { { "hello.clustered", "Clustered", 0x01 }, { "hello.is_head", "Head", 0x02 } } },
      { 3, 1, R, "clustering round", u8("hello.round", "Clustering round") },
      { 4, 1, R, "willingness", u8("hello.willingness", "Willingness") },
      { 5, 1, R, "hops to the head (0 head, 255 unknown)", u8("hello.hops_to_head", "Hops to the head (255 unknown)") },
      { 6, 1, C, "social level (hops from the leader; 255 unassigned)",
        u8("hello.social_level", "Social level (hops from the leader; 255 unassigned)") },
      { 7, 1, R, "reserved", UNSHOWN },
      { 8, 4, R, "head id (0.0.0.0 unclustered)", ip("hello.head", "Head") },
      { 12, 4, C, "leader id (0.0.0.0 unknown)", ip("hello.leader", "Leader") },
      { 16, 2, C, "velocity identification sequence number (heads; 0 from other nodes)",
        u16("hello.velocity_seq", "Velocity identification sequence number") },
      { 18, 2, C, "followed group's sequence number (0 if none)",
        u16("hello.followed_seq", "Followed group's sequence number") },
      { 20, 4, C, "followed group's head id (0.0.0.0 none)", ip("hello.followed_head", "Followed group's head") },
      { 24, 8, C, "position x, y", xy("hello.pos_x", "Position x (m)", "hello.pos_y", "Position y (m)") },
      { 32, 8, C, "velocity x, y", xy("hello.vel_x", "Velocity x (m/s)", "hello.vel_y", "Velocity y (m/s)") },
      { 40, 2, R, "number of neighbour entries k", u16("hello.neighbours", "Neighbour entries"), count = true },
      { 42, 2, R, "reserved", UNSHOWN },
    },
    list = {
      44, "16 k", "R, C", "neighbour entries (below)", label = "Neighbour",
      entry = {
        { 0, 4, R, "neighbour address", ip("hello.nb.addr", "Neighbour") },
        { 4, 1, R, "RFC 3626 link code",
          bits { { "hello.nb.link_type", "Link type", 0x03, LINK_TYPES },
            { "hello.nb.neighbour_type", "Neighbour type", 0x0c, NEIGH_TYPES } } },
        { 5, 1, R, "flags: bit 0 clustered, bit 1 head, bit 2 in the sender's cluster",
          bits { { "hello.nb.clustered", "Clustered", 0x01 }, { "hello.nb.is_head", "Head", 0x02 },
            { "hello.nb.same_cluster", "In the sender's cluster", 0x04 } } },
        { 6, 2, R, "the neighbour's degree", u16("hello.nb.degree", "Neighbour's degree") },
        { 8, 8, C, "the neighbour's last reported position x, y",
          xy("hello.nb.pos_x", "Last reported position x (m)", "hello.nb.pos_y", "Last reported position y (m)") },
      },
    },
  },
  [131] = { -- C-HELLO
    fixed = {
      { 0, 8, C, "group centre P_m",
        xy("chello.centre_x", "Group centre x (m)", "chello.centre_y", "Group centre y (m)") },
      { 8, 4, C, "equivalent radius R_m", f32("chello.radius", "Equivalent radius (m)") },
      { 12, 8, C, "group velocity V_m (the leader's)",
        xy("chello.vel_x", "Group velocity x (m/s)", "chello.vel_y", "Group velocity y (m/s)") },
      { 20, 4, C, "leader id (0.0.0.0 unknown)", ip("chello.leader", "Leader") },
      { 24, 2, C, "velocity identification sequence number",
        u16("chello.velocity_seq", "Velocity identification sequence number") },
      { 26, 2, C, "followed group's sequence number (0 if none)",
        u16("chello.followed_seq", "Followed group's sequence number") },
      { 28, 4, C, "followed group's head id (0.0.0.0 none)", ip("chello.followed_head", "Followed group's head") },
      { 32, 2, R, "the head's short-channel degree", u16("chello.degree", "Head's short-channel degree") },
      { 34, 2, R, "UAVs in the group, head included", u16("chello.group_size", "UAVs in the group") },
      { 36, 2, R, "number of group entries g", u16("chello.groups", "Group entries"), count = true },
      { 38, 2, R, "reserved", UNSHOWN },
    },
    list = {
      40, "28 g", "R, C", "neighbouring groups (below)", label = "Group of head",
      entry = {
        { 0, 4, R, "head id", ip("chello.gr.head", "Head") },
        { 4, 1, R, "long-channel link code", hex("chello.gr.link_code", "Long-channel link code") },
        { 5, 1, R, "reserved", UNSHOWN },
        { 6, 2, R, "group size (as its last C-HELLO said; 0 if not heard)", u16("chello.gr.size", "Group size") },
        { 8, 8, C, "group centre",
          xy("chello.gr.centre_x", "Group centre x (m)", "chello.gr.centre_y", "Group centre y (m)") },
        { 16, 4, C, "equivalent radius", f32("chello.gr.radius", "Equivalent radius (m)") },
        { 20, 8, C, "group velocity",
          xy("chello.gr.vel_x", "Group velocity x (m/s)", "chello.gr.vel_y", "Group velocity y (m/s)") },
      },
    },
  },
  [132] = { -- CMN
    fixed = {
      { 0, 8, C, "group force F_m, m/s^2",
        xy("cmn.force_x", "Group force x (m/s^2)", "cmn.force_y", "Group force y (m/s^2)") },
      { 8, 2, R, "the head's degree (for merging)", u16("cmn.degree", "Head's degree") },
      { 10, 1, R, "round in which the head was elected", u8("cmn.round", "Round of the head's election") },
      { 11, 1, R, "reserved", UNSHOWN },
      { 12, 2, R, "number of members m", u16("cmn.members", "Members"), count = true },
      { 14, 2, R, "reserved", UNSHOWN },
    },
    list = {
      16, "8 m", "R, C", "members (below)", label = "Member",
      entry = {
        { 0, 4, R, "member id", ip("cmn.member", "Member") },
        { 4, 1, R, "hops from the head", u8("cmn.hops", "Hops from the head") },
        { 5, 1, C, "social rank (hops from the leader; 255 unassigned)",
          u8("cmn.rank", "Social rank (hops from the leader; 255 unassigned)") },
        { 6, 2, R, "reserved", UNSHOWN },
      },
    },
  },
  [133] = { -- HTC
    fixed = {
      { 0, 2, R, "ANSN", u16("htc.ansn", "ANSN") },
      { 2, 2, R, "number of heads h", u16("htc.heads", "Advertised heads"), count = true },
      { 4, 2, R, "number of members m", u16("htc.members", "Members"), count = true },
      { 6, 2, R, "reserved", UNSHOWN },
    },
    list = {
      8, "4 (h + m)", "R", "addresses (below)",
      entry = {
        { 0, 4, R,
          "address: the h advertised heads (the originator's backbone links) first, then the m members of its cluster",
          by_count = { ip("htc.head", "Advertised head"), ip("htc.member", "Member") } },
      },
    },
  },
  [134] = { -- CLUSTER_STATE
    fixed = {
      { 0, 2, R, "connectivity degree (as in BINC HELLO)", u16("cs.degree", "Connectivity degree") },
      { 2, 1, R, "state: bit 0 clustered, bit 1 head",
        bits { { "cs.clustered", "Clustered", 0x01 }, { "cs.is_head", "Head", 0x02 } } },
      { 3, 1, R, "clustering round", u8("cs.round", "Clustering round") },
      { 4, 1, R, "hops to the head (0 head, 255 unknown)", u8("cs.hops_to_head", "Hops to the head (255 unknown)") },
      { 5, 3, R, "reserved", UNSHOWN },
      { 8, 4, R, "head id (0.0.0.0 unclustered)", ip("cs.head", "Head") },
      { 12, 2, R, "number of entries k", u16("cs.neighbours", "Symmetric neighbours"), count = true },
      { 14, 2, R, "reserved", UNSHOWN },
    },
    list = {
      16, "8 k", "R", "symmetric neighbours (below)", label = "Neighbour",
      entry = {
        { 0, 4, R, "symmetric neighbour address", ip("cs.nb.addr", "Symmetric neighbour") },
        { 4, 1, R, "flags (as in BINC HELLO entries)", hex("cs.nb.flags", "Flags") },
        { 5, 1, R, "reserved", UNSHOWN },
        { 6, 2, R, "the neighbour's degree", u16("cs.nb.degree", "Neighbour's degree") },
      },
    },
  },
  [135] = { -- CIA
    fixed = {
      { 0, 2, R, "the head's degree", u16("cia.degree", "Head's degree") },
      { 2, 1, R, "round of the head's election", u8("cia.round", "Round of the head's election") },
      { 3, 1, R, "reserved", UNSHOWN },
      { 4, 2, R, "number of members m", u16("cia.members", "Members"), count = true },
      { 6, 2, R, "reserved", UNSHOWN },
    },
    list = {
      8, "8 m", "R", "members (below)", label = "Member",
      entry = {
        { 0, 4, R, "member id", ip("cia.member", "Member") },
        { 4, 1, R, "hops from the head", u8("cia.hops", "Hops from the head") },
        { 5, 3, R, "reserved", UNSHOWN },
      },
    },
  },
  [136] = { -- TIER_HELLO
    fixed = {
      { 0, 1, R, "level of the tier (3: heads clustering among themselves)", u8("tier.level", "Level") },
      { 1, 1, R, "state: bit 0 clustered, bit 1 tier head",
        bits { { "tier.clustered", "Clustered", 0x01 }, { "tier.is_head", "Tier head", 0x02 } } },
      { 2, 1, R, "clustering round (0 for a member)", u8("tier.round", "Clustering round") },
      { 3, 1, R, "hops to the tier head (0 head, 255 unknown)", u8("tier.hops", "Hops to the tier head (255 unknown)") },
      { 4, 2, R, "degree in the tier's graph (as the election counts it)", u16("tier.degree", "Tier degree") },
      { 6, 2, R, "number of entries k", u16("tier.neighbours", "Tier neighbours"), count = true },
      { 8, 4, R, "tier head id (0.0.0.0 unclustered)", ip("tier.head", "Tier head") },
    },
    list = {
      12, "8 k", "R", "tier neighbours (below)", label = "Tier neighbour",
      entry = {
        { 0, 4, R, "tier neighbour id", ip("tier.nb.addr", "Tier neighbour") },
        { 4, 2, R, "its degree, as its last TIER_HELLO said", u16("tier.nb.degree", "Its degree") },
        { 6, 1, R, "its state bits, and bit 2: in the sender's tier cluster", hex("tier.nb.flags", "Flags") },
        { 7, 1, R, "reserved", UNSHOWN },
      },
    },
  },
  [137] = { -- TIER_HTC
    fixed = {
      { 0, 2, R, "ANSN", u16("thtc.ansn", "ANSN") },
      { 2, 2, R, "number of bordering tier heads t", u16("thtc.tiers", "Bordering tier heads"), count = true },
      { 4, 2, R, "number of heads h", u16("thtc.heads", "Heads"), count = true },
      { 6, 2, R, "number of UAVs u", u16("thtc.uavs", "UAVs"), count = true },
    },
    list = {
      8, "4 (t + h + u)", "R", "addresses (below)",
      entry = {
        { 0, 4, R,
          "address: the t tier heads whose tier clusters border the originator's, then the h heads of its tier cluster, then the u other UAVs of their clusters",
          by_count = { ip("thtc.tier", "Bordering tier head"), ip("thtc.head", "Head"), ip("thtc.uav", "UAV") } },
      },
    },
  },
}

-- Load-time checks and derived values -------------------------------------

-- The rows must tile their part from byte 0, in order, and every part a
-- row shows must lie inside the row. Returns the part's length.
local function tiled(rows, what)
  local at = 0
  for _, row in ipairs(rows) do
    assert(row[1] == at, string.format("%s: row %q starts at %d, not %d", what, row[4], row[1], at))
    for _, shown in ipairs(row.by_count or { row[5] }) do
      for _, p in ipairs(shown) do
        assert(p[2] + p[3] <= row[2], string.format("%s: row %q shows bytes beyond its %d", what, row[4], row[2]))
      end
    end
    at = at + row[2]
  end
  return at
end

-- The R/C column the docs give a list row: the purposes of the entry's
-- rows, "R", "C" or "R, C".
local function purposes(rows)
  local has = {}
  for _, row in ipairs(rows) do has[row[3]] = true end
  return (has[R] and has[C]) and "R, C" or (has[R] and R or C)
end

for t, l in pairs(LAYOUTS) do
  local what = NAMES[t]
  l.name = what
  l.fixed_len = tiled(l.fixed, what)
  l.counts = {}
  for _, row in ipairs(l.fixed) do
    if row.count then l.counts[#l.counts + 1] = row end
  end
  l.entry_len = 0
  if l.list then
    local list = l.list
    l.entry_len = tiled(list.entry, what .. " entry")
    assert(list[1] == l.fixed_len, what .. ": the list row must follow the fixed part")
    assert(tonumber(list[2]:match("^%d+")) == l.entry_len, what .. ": the list row's size is not one entry's")
    assert(list[3] == purposes(list.entry), what .. ": the list row's R/C is not its entries'")
    assert(#l.counts > 0, what .. ": a list needs a count row")
    assert(not list.label or list.entry[1][2] == 4, what .. ": a labelled entry starts with an address")
    for _, row in ipairs(list.entry) do
      assert(not row.by_count or #row.by_count == #l.counts, what .. ": by_count needs one display per count")
    end
  end
  -- One subtree per purpose ("Routing", "Control"), in the order of its
  -- first row, over the bytes from its first row to its last. Entries of a
  -- single purpose go inside that purpose's subtree, which then runs to
  -- the end of the body; entries that mix R and C sit beside the subtrees.
  l.groups = {}
  local of = {}
  for _, row in ipairs(l.fixed) do
    local g = of[row[3]]
    if not g then
      g = { purpose = row[3], label = row[3] == R and "Routing" or "Control", first = row[1] }
      g.nests = l.list ~= nil and l.list[3] == row[3]
      of[row[3]] = g
      l.groups[#l.groups + 1] = g
    end
    g.last = row[1] + row[2]
  end
end
assert(tiled(HEADER, "message header") == 12, "the message header is 12 bytes")

-- The generic dissector -----------------------------------------------------

local e_short =
  ProtoExpert.new("binc.malformed", "Malformed BINC message body", expert.group.MALFORMED, expert.severity.ERROR)
binc.experts = { e_short }

-- Adds the fields of `rows` read from `at` in tvb, each row's under the
-- tree `into(purpose)` returns; `which` is the count an entry belongs to.
local function add_rows(tvb, at, rows, into, which)
  for _, row in ipairs(rows) do
    local tree = into(row[3])
    for _, p in ipairs(row.by_count and row.by_count[which] or row[5]) do
      tree:add(p[1], tvb(at + row[1] + p[2], p[3]))
    end
  end
end

-- Dissects the body of `len` bytes at `at` under the message tree `msg`, as
-- layout `l` says. Returns the length the body needs when it is shorter
-- (and adds nothing), nil when it fits.
local function dissect_body(l, tvb, at, len, msg)
  if len < l.fixed_len then return l.fixed_len end
  local counts, total = {}, 0
  for i, row in ipairs(l.counts) do
    counts[i] = tvb(at + row[1], row[2]):uint()
    total = total + counts[i]
  end
  local need = l.fixed_len + l.entry_len * total
  if len < need then return need end
  local trees = {}
  for _, g in ipairs(l.groups) do
    local stop = g.nests and len or g.last
    trees[g.purpose] = msg:add(binc, tvb(at + g.first, stop - g.first), g.label)
  end
  add_rows(tvb, at, l.fixed, function(p) return trees[p] end)
  if not l.list then return nil end
  local parent = trees[l.list[3]] or msg
  local o = at + l.fixed_len
  for which, n in ipairs(counts) do
    for _ = 1, n do
      local tree = parent
      if l.list.label then
        tree = parent:add(binc, tvb(o, l.entry_len), l.list.label .. " " .. tostring(tvb(o, 4):ipv4()))
      end
      add_rows(tvb, o, l.list.entry, function() return tree end, which)
      o = o + l.entry_len
    end
  end
  return nil
end

local udp_src = Field.new("udp.srcport")
local udp_dst = Field.new("udp.dstport")

function binc.dissector(tvb, pinfo, tree)
  local srcs, dsts = { udp_src() }, { udp_dst() }
  for i, s in ipairs(srcs) do
    local d = dsts[i]
    if s.value == 698 or (d and d.value == 698) then
      local start = s.offset + 8
      local len = tvb:len() - start
      if len >= 4 then
        local plen = math.min(tvb(start, 2):uint(), len)
        local o = start + 4
        local root = nil
        while o + 12 <= start + plen do
          local mtype, msize = tvb(o, 1):uint(), tvb(o + 2, 2):uint()
          if msize < 12 then break end
          local l = LAYOUTS[mtype]
          if l then
            root = root or tree:add(binc, tvb(start, plen))
            local avail = math.min(msize, start + plen - o)
            local m = root:add(binc, tvb(o, avail), l.name .. " from " .. tostring(tvb(o + 4, 4):ipv4()))
            add_rows(tvb, o, HEADER, function() return m end)
            local need = dissect_body(l, tvb, o + 12, avail - 12, m)
            if need then
              m:add_proto_expert_info(e_short, string.format("%s body of %d bytes, needs %d", l.name, avail - 12, need))
            end
          end
          o = o + msize
        end
      end
    end
  end
end

register_postdissector(binc)
